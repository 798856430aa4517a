"""`vasctk <command> [hydra overrides]`: one entry point, composed by the configs in ``conf/``."""

from __future__ import annotations

import json
import logging
import os
import sys
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path

import hydra
from hydra.core.hydra_config import HydraConfig
from omegaconf import DictConfig, OmegaConf

from . import CONF_DIR
from .config.schema import register_configs

log = logging.getLogger("vasctk")

USAGE = """usage: vasctk <command> [key=value ...] [-m] [--cfg job]

commands:
  phantom show|list   draw a phantom with its correct path (PNG) / list phantoms
  rollout             run the env with a random or forward policy (trajectory PNG + CSV)
  train               train an agent (DSAC-AE, SAC-Discrete, SAC); resume=<run dir> continues
  eval                evaluate run=<dir> or a scripted policy=expert|forward|... (eval=paper|split)
  report PATH...      report on run / multirun dirs [out=DIR] [archive=true] (md, html, PNG, CSV)
  export              run=<dir> format=torchscript|onnx [checkpoint=best] [out=FILE]
  record              record episodes: policy=random|forward|...|checkpoint:<run> episodes=N out=DIR
  record info|check   summarise / validate a recording folder
  robot emulate       a robot emulator on a pseudo-terminal, with a camera stream
  robot calibrate     camera calibration from a reference frame (+ overlay PNG)
  robot check         connect, report firmware and telemetry, bounded motion test

Config groups: phantom, backend, obs, action, reward, algo, eval, experiment, budget
(budget=cpu: the studies scaled down for a CPU; it brings conf/budget_recipe/ and
conf/budget_phantom/ with it).
Any command runs on the real robot with backend=serial (docs/robot.md).
Examples: vasctk phantom show phantom=fig8
          vasctk rollout obs=state action=continuous rollout.episodes=5
          vasctk train --cfg job algo=dsac_ae reward=dense
"""


def _typed(cfg: DictConfig):
    from .config.validate import validate

    return validate(OmegaConf.to_object(cfg))


def _run_dir() -> Path:
    return Path(HydraConfig.get().runtime.output_dir)


def _phantom_show(cfg: DictConfig) -> None:
    from . import phantoms
    from .phantoms.render import show_phantom

    c = _typed(cfg)
    with _exit_2_on(phantoms.PhantomError):
        tree = phantoms.load(c.phantom)
    out = Path(c.out) if c.out else _run_dir() / f"phantom_{tree.name}.png"
    show_phantom(tree, out, target_index=c.phantom.target)
    log.info(
        "phantom %s: correct path %.1f mm, %d targets -> %s",
        tree.name,
        tree.correct_path(c.phantom.target).length,
        len(tree.targets),
        out,
    )


def _phantom_list(cfg: DictConfig) -> None:
    from .phantoms import ANATOMY_SETS, available

    log.info("phantoms: %s, mask", ", ".join(available()))
    for name, seeds in ANATOMY_SETS.items():
        log.info("anatomy set %-5s: %s", name, ", ".join(f"proc{s}" for s in seeds))


def _rollout(cfg: DictConfig) -> None:
    from .rollout import run_rollout

    run_rollout(_typed(cfg), _run_dir())


@contextmanager
def _exit_2_on(*errors: type[Exception]):
    """A user's mistake (bad path, checkpoint, config) ends the command with its message and
    status 2, not a traceback."""
    try:
        yield
    except errors as e:
        log.error("%s", e)
        raise SystemExit(2) from e


def _robot_errors() -> tuple[type[Exception], ...]:
    """What a real robot's link, camera or calibration raises: the user's to fix."""
    from .robot.calibration import CalibrationError
    from .robot.camera import CameraError
    from .robot.driver import RobotFault, RobotLinkError

    return RobotLinkError, RobotFault, CameraError, CalibrationError


def _plain_logging(fmt: str = "[%(asctime)s][%(name)s][%(levelname)s] - %(message)s") -> None:
    """Logging for the commands that run without Hydra (report, export, record info)."""
    logging.basicConfig(level=logging.INFO, format=fmt)


RESUMABLE = ("train.", "device=")


def _resume_config(run_dir: Path):
    """The run's own config plus this command's ``train.*`` and ``device`` overrides, so a
    resumed run can be given more steps or another device, but not another experiment."""
    from .runs.artifacts import load_run_config

    extra = [o for o in HydraConfig.get().overrides.task if o.startswith(RESUMABLE)]
    return load_run_config(run_dir, extra)


def _train(cfg: DictConfig) -> None:
    from .phantoms import PhantomError
    from .recordings import RecordingError
    from .runs.artifacts import write_run_record
    from .runs.checkpoint import CheckpointError
    from .train.trainer import Trainer, TrainingError

    resume = bool(cfg.resume)
    errors = (TrainingError, CheckpointError, PhantomError, RecordingError, ValueError)
    with _exit_2_on(*errors, *_robot_errors()):
        if resume:
            run_dir = Path(cfg.resume)
            if not (run_dir / "checkpoints" / "last.pt").is_file():
                raise CheckpointError(
                    f"resume={run_dir}: no checkpoints/last.pt there; give the directory of a "
                    "run that was started with `vasctk train`"
                )
            c = _resume_config(run_dir)
        else:
            run_dir, c = _run_dir(), _typed(cfg)
        if not resume:
            log.info("%s -> %s", _summary(c), run_dir)
        _share_cores_among_parallel_jobs(c)
        trainer = Trainer(c, run_dir, resume=resume)  # refuses a directory holding a run
        if not resume:  # after the trainer claimed the directory: .hydra/ may be another's
            write_run_record(run_dir, cfg, list(HydraConfig.get().overrides.task))
        trainer.run()


def _summary(c) -> str:
    """One line of what is about to train: the choices a reader of the log needs first."""
    choices = HydraConfig.get().runtime.choices
    algo = c.algo.name + (f" ({c.algo.aux_loss})" if c.algo.name == "dsac_ae" else "")
    obs = f"{c.obs.kind} {c.obs.image_size} px" if c.obs.kind == "image" else c.obs.kind
    chosen = [g for g in ("experiment", "budget") if choices.get(g) not in (None, "null")]
    preset = ", ".join(f"{g}={choices[g]}" for g in chosen)
    return (
        f"train {algo} on {c.phantom.name}, obs={obs}, action={c.action.kind}, "
        f"reward={c.reward.name}, {c.train.total_steps} env steps, seed {c.seed}"
        + (f" ({preset})" if preset else "")
    )


def _share_cores_among_parallel_jobs(c) -> None:
    """In a local parallel sweep (hydra/launcher=joblib) give each job its share of the
    cores, unless train.learner_threads is set: with every job's torch taking all of them,
    three jobs on 2 cores ran at 7 env steps/s each, at 28 with one thread each (README)."""
    if c.train.learner_threads > 0 or c.device not in ("cpu", "auto"):
        return
    launcher = HydraConfig.get().launcher
    n_jobs = launcher.get("n_jobs") if "joblib" in str(launcher.get("_target_", "")) else None
    if n_jobs is None:
        return
    cores = os.cpu_count() or 1
    jobs = cores if n_jobs < 0 else max(1, int(n_jobs))
    if jobs > 1:
        from .train.trainer import learner_threads_for

        c.train.learner_threads = learner_threads_for(c.train, cores // jobs)
        log.info(
            "%d parallel jobs on %d cores: %d learner thread(s) each",
            jobs,
            cores,
            c.train.learner_threads,
        )


def _eval(cfg: DictConfig) -> None:
    from .evaluation.command import evaluate_run, evaluate_scripted
    from .evaluation.policies import SCRIPTED
    from .phantoms import PhantomError
    from .recordings import RecordingError
    from .runs.checkpoint import CheckpointError

    errors = (CheckpointError, PhantomError, RecordingError, ValueError, *_robot_errors())
    with _exit_2_on(*errors):
        if cfg.run:
            evaluate_run(cfg.run, list(HydraConfig.get().overrides.task), video=cfg.video)
        elif cfg.policy:
            evaluate_scripted(_typed(cfg), _run_dir())
        else:
            raise ValueError(
                "vasctk eval needs run=<run dir or checkpoint .pt> or a scripted "
                f"policy={'|'.join(SCRIPTED)}"
            )


def _report(args: list[str]) -> int:
    """`vasctk report PATH... [out=DIR] [note=TEXT] [archive=true]`: plain arguments, no
    config needed."""
    from .report import build_report

    _plain_logging()
    opts = dict(a.split("=", 1) for a in args if "=" in a)
    paths = [Path(a) for a in args if "=" not in a]
    unknown = set(opts) - {"out", "note", "archive"}
    archive = opts.get("archive", "false").lower()
    if not paths or unknown or archive not in ("true", "false"):
        sys.stderr.write(
            "usage: vasctk report PATH... [out=DIR] [note=TEXT] [archive=true|false]"
            + (f"\nunknown option(s): {', '.join(sorted(unknown))}" if unknown else "")
            + (
                f"\narchive={opts['archive']}: use true or false"
                if "archive" in opts and archive not in ("true", "false")
                else ""
            )
            + "\n"
        )
        return 2
    out = Path(opts["out"]) if "out" in opts else paths[0] / "report"
    with _exit_2_on(FileNotFoundError):
        build_report(paths, out, note=opts.get("note", ""), archive=archive == "true")
    return 0


def _export(args: list[str]) -> int:
    """`vasctk export run=<dir> format=torchscript|onnx [checkpoint=best] [out=FILE]`."""
    from .export import export
    from .runs.checkpoint import CheckpointError

    _plain_logging()
    opts = dict(a.split("=", 1) for a in args if "=" in a)
    unknown = set(opts) - {"run", "format", "checkpoint", "out"}
    if "run" not in opts or unknown or len(opts) != len(args):
        sys.stderr.write(
            "usage: vasctk export run=<run dir> format=torchscript|onnx "
            "[checkpoint=best|last|step_<N>] [out=FILE]\n"
        )
        return 2
    with _exit_2_on(CheckpointError, ValueError, RuntimeError):
        export(
            Path(opts["run"]),
            opts.get("format", "torchscript"),
            opts.get("checkpoint", "best"),
            Path(opts["out"]) if "out" in opts else None,
        )
    return 0


def _record(cfg: DictConfig) -> None:
    from .evaluation.policies import agent_policy, scripted
    from .recordings import RecordingError
    from .recordings.recorder import record
    from .runs.artifacts import load_agent
    from .runs.checkpoint import CheckpointError

    c = _typed(cfg)
    with _exit_2_on(RecordingError, CheckpointError, ValueError, *_robot_errors()):
        if not c.out:
            raise ValueError("vasctk record needs out=<recording folder>")
        name = c.policy or "random"
        discrete = c.action.kind == "discrete"
        if name.startswith("checkpoint:"):  # the run's best checkpoint (last if none)
            agent, _ = load_agent(Path(name.split(":", 1)[1]), "best")
            policy = agent_policy(agent, discrete)
        else:
            policy = scripted(name, discrete, seed=c.seed)
        record(c, Path(c.out), policy, c.episodes)


def _record_inspect(action: str, args: list[str]) -> int:
    """`vasctk record info|check <path>`."""
    from .recordings import Recording, RecordingError

    _plain_logging("%(message)s")
    if len(args) != 1:
        sys.stderr.write(f"usage: vasctk record {action} <recording folder>\n")
        return 2
    with _exit_2_on(RecordingError):
        rec = Recording(Path(args[0]))
        if action == "info":
            sys.stdout.write(json.dumps(rec.info(), indent=2) + "\n")
            return 0
        problems = rec.check()
    for p in problems:
        log.error("%s", p)
    log.info("%s: %d episodes checked, %d problems", args[0], len(rec), len(problems))
    return 1 if problems else 0


def _robot_emulate(cfg: DictConfig) -> None:
    import signal

    from . import phantoms
    from .robot.emulator import RobotEmulator

    c = _typed(cfg)
    wire = c.backend.simulated_wire()
    emulator = RobotEmulator(phantoms.load(c.phantom), c.emulator, wire)

    def stop(signum, frame):  # SIGTERM ends the emulator as Ctrl-C does
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)
    sys.stdout.write(json.dumps(emulator.endpoint(), indent=2) + "\n")
    sys.stdout.flush()
    try:
        emulator.serve()
    except KeyboardInterrupt:
        log.info("emulator stopped")


def _robot_calibrate(cfg: DictConfig) -> None:
    from .phantoms import PhantomError, pixel_pair
    from .robot.calibration import CalibrationError, calibrate
    from .robot.camera import Camera, CameraError

    c = _typed(cfg)
    k = c.calibrate
    source = c.backend.camera_source()
    roi, outset, targets, width = k.roi, k.outset_px, k.targets_px, k.plate_width_mm
    with _exit_2_on(CalibrationError, CameraError, PhantomError, ValueError, OSError):
        if k.endpoint:
            ep = json.loads(Path(k.endpoint).read_text())
            source = source or ep["camera"]
            roi, outset = roi or ep["roi"], outset or ep["outset_px"]
            targets, width = targets or ep["targets_px"], ep.get("plate_width_mm", width)
        if not source or not roi or not outset or not targets:
            raise CalibrationError(
                "vasctk robot calibrate needs backend=serial backend.camera=<source> "
                "calibrate.roi=[x,y,w,h] calibrate.outset_px=[c,r] calibrate.targets_px=[[c,r]] "
                "(or calibrate.endpoint=<emulator endpoint file>)"
            )
        targets = [pixel_pair(t, f"calibrate.targets_px[{i}]") for i, t in enumerate(targets)]
        out = Path(c.out) if c.out else _run_dir() / "calibration"
        cal, overlay = calibrate(Camera.snapshot(source), roi, outset, targets, width, out)
        tree = cal.phantom()
        log.info(
            "calibration -> %s (correct path %.1f mm, %d targets); check %s",
            out, tree.correct_path(0).length, len(tree.targets), overlay,
        )  # fmt: skip


def _robot_check(cfg: DictConfig) -> None:
    from .robot.check import check_robot

    with _exit_2_on(ValueError, *_robot_errors()):
        check_robot(_typed(cfg).backend)


def _hydra(task: Callable[[DictConfig], None], prog: str, args: list[str]) -> int:
    from .config.validate import ConfigError

    def guarded(cfg: DictConfig) -> None:  # a value out of range ends every command the same way
        try:
            with _exit_2_on(ConfigError):
                task(cfg)
        except KeyboardInterrupt:  # Ctrl-C outside training (which saves and exits itself)
            log.warning("interrupted (Ctrl-C): stopped")
            raise SystemExit(130) from None

    register_configs()
    sys.argv = [prog, *args]
    try:
        hydra.main(version_base=None, config_path=str(CONF_DIR), config_name="config")(guarded)()
    except SystemExit as e:
        return int(e.code or 0)
    return 0


def _one_job(args: list[str]) -> list[str]:
    """One job unless the command line asks for a sweep: an experiment preset's seed sweep
    (hydra.mode=MULTIRUN) is for training; under `vasctk eval policy=expert` or `record` it
    ran the same episodes once per seed."""
    if any(a in ("-m", "--multirun") or a.startswith("hydra.mode=") for a in args):
        return args
    return [*args, "hydra.mode=RUN"]


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    # TorchRL logs every storage it allocates at INFO; RL_LOGGING_LEVEL=INFO brings it back
    os.environ.setdefault("RL_LOGGING_LEVEL", "WARNING")
    if not argv or argv[0] in ("-h", "--help", "help"):
        sys.stdout.write(USAGE)
        return 0
    cmd, rest = argv[0], argv[1:]
    if cmd == "phantom":
        action = "show"
        if rest and "=" not in rest[0] and not rest[0].startswith("-"):
            action, rest = rest[0], rest[1:]
        tasks = {"show": _phantom_show, "list": _phantom_list}
        if action not in tasks:
            sys.stderr.write(f"vasctk phantom: unknown action '{action}' (use show or list)\n")
            return 2
        return _hydra(tasks[action], f"vasctk-phantom-{action}", rest)
    if cmd == "rollout":
        return _hydra(_rollout, "vasctk-rollout", rest)
    if cmd == "train":
        resume = [a.split("=", 1)[1] for a in rest if a.startswith("resume=")]
        if resume and resume[0]:
            if not (Path(resume[0]) / "checkpoints" / "last.pt").is_file():
                # before Hydra creates its run directory: a typo must not leave a folder
                sys.stderr.write(
                    f"vasctk train: resume={resume[0]}: no checkpoints/last.pt there; give the "
                    "directory of a run that was started with `vasctk train`\n"
                )
                return 2
            # log into the resumed run's directory, keeping its own .hydra/ untouched
            rest = [*rest, f"hydra.run.dir={resume[0]}", "hydra.output_subdir=.hydra_resume"]
        return _hydra(_train, "vasctk-train", rest)
    if cmd == "eval":
        return _hydra(_eval, "vasctk-eval", _one_job(rest))
    if cmd == "report":
        return _report(rest)
    if cmd == "export":
        return _export(rest)
    if cmd == "record":
        if rest and rest[0] in ("info", "check"):
            return _record_inspect(rest[0], rest[1:])
        return _hydra(_record, "vasctk-record", _one_job(rest))
    if cmd == "robot":
        tasks = {"emulate": _robot_emulate, "calibrate": _robot_calibrate, "check": _robot_check}
        if not rest or rest[0] not in tasks:
            sys.stderr.write("usage: vasctk robot emulate|calibrate|check [key=value ...]\n")
            return 2
        return _hydra(tasks[rest[0]], f"vasctk-robot-{rest[0]}", rest[1:])
    sys.stderr.write(f"vasctk: unknown command '{cmd}'\n\n{USAGE}")
    return 2


if __name__ == "__main__":
    raise SystemExit(main())
