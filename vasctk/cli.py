"""`vasctk <command> [key=value ...]`: one entry point, a table of commands
([`COMMANDS`][vasctk.cli.COMMANDS]), each with its own config node
([`vasctk.config.commands`][vasctk.config.commands]) composed by Hydra."""

from __future__ import annotations

import dataclasses
import json
import logging
import os
import signal
import sys
import threading
from collections.abc import Callable
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import hydra
from hydra.core.hydra_config import HydraConfig
from hydra.errors import HydraException
from omegaconf import DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from . import CONF_DIR
from .config import commands as C
from .config.compose import override_key as _key
from .config.schema import register_configs

log = logging.getLogger("vasctk")


def _run_dir() -> Path:
    return Path(HydraConfig.get().runtime.output_dir)


def _experiment_overrides(schema: type) -> list[str]:
    """This command line's overrides of the experiment: the command's own keys aside."""
    own = C.own_keys(schema)
    return [o for o in HydraConfig.get().overrides.task if _key(o).split(".")[0] not in own]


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


# ---------------------------------------------------------------------- the commands


def _phantom_show(c: C.PhantomShowCommand) -> None:
    from . import phantoms
    from .phantoms.render import show_phantom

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


def _phantom_list(c: C.PhantomListCommand) -> None:
    from .phantoms import ANATOMY_SETS, anatomy_set, available, members

    log.info("phantoms: %s, mask", ", ".join(available()))
    for name in ANATOMY_SETS:
        kept = anatomy_set(name)
        dropped = len(members(name)) - len(kept)
        note = f" ({dropped} left out: no target reached at certification)" if dropped else ""
        log.info("anatomy set %-11s: %s%s", name, ", ".join(kept), note)


def _rollout(c: C.RolloutCommand) -> None:
    from .rollout import run_rollout

    with _exit_2_on(ValueError):
        run_rollout(c, _run_dir(), c.policy, c.episodes)


RESUMABLE = ("train.", "device=")


def _train(c: C.TrainCommand) -> None:
    from .phantoms import PhantomError
    from .recordings import RecordingError
    from .runs.artifacts import load_run_config, write_run_record
    from .runs.checkpoint import CheckpointError
    from .train.trainer import Trainer, TrainingError

    errors = (TrainingError, CheckpointError, PhantomError, RecordingError, ValueError)
    with _exit_2_on(*errors, *_robot_errors()):
        overrides, resume = _experiment_overrides(C.TrainCommand), bool(c.resume)
        if resume:
            # the run's own config plus this command's train.* and device overrides, so a
            # resumed run can be given more steps or another device, not another experiment
            run_dir = Path(c.resume)
            c = load_run_config(run_dir, [o for o in overrides if o.startswith(RESUMABLE)])
        else:
            run_dir = _run_dir()
            log.info("%s -> %s", _summary(c), run_dir)
            _warn_if_the_papers_full_budget(c)
        experiment = C.experiment_of(c)  # what the run saves: before the cores are shared
        _share_cores_among_parallel_jobs(c)
        trainer = Trainer(c, run_dir, resume=resume)  # refuses a directory holding a run
        if not resume:  # after the trainer claimed the directory: .hydra/ may be another's
            write_run_record(run_dir, experiment, overrides)
        trainer.run()


def _summary(c) -> str:
    """One line of what is about to train: the choices a reader of the log needs first."""
    choices = HydraConfig.get().runtime.choices
    loss = c.algo.reconstruction()
    algo = c.algo.name + (f" ({loss})" if loss != "none" else "")
    obs = f"{c.obs.kind} {c.obs.image_size} px" if c.obs.kind == "image" else c.obs.kind
    chosen = [g for g in ("experiment", "budget") if choices.get(g) not in (None, "null")]
    preset = ", ".join(f"{g}={choices[g]}" for g in chosen)
    return (
        f"train {algo} on {c.phantom.name}, obs={obs}, action={c.action.kind}, "
        f"reward={c.reward.name}, {c.train.total_steps} env steps, seed {c.seed}"
        + (f" ({preset})" if preset else "")
    )


def _warn_if_the_papers_full_budget(c) -> None:
    """A bare ``vasctk train`` runs the paper's Table I settings: on a CPU that is days, so
    say so before it starts, and name the few-minute run."""
    import torch

    choices = HydraConfig.get().runtime.choices
    bare = choices.get("experiment") in (None, "null") and choices.get("budget") == "paper"
    on_cpu = c.device == "cpu" or (c.device == "auto" and not torch.cuda.is_available())
    if bare and on_cpu and c.obs.kind == "image":
        updates = int((c.train.total_steps - c.algo.learning_starts) * c.algo.updates_per_step)
        hours = updates / 3600
        takes = f"{hours:.0f} hours" if hours >= 1 else f"{60 * hours:.0f} minutes"
        log.warning(
            "no experiment= or budget= given: these are the paper's Table I settings "
            "(%d px images, batch %d, %d env steps, %d updates); a CPU runs under one such "
            "update a second (`make bench`), so this takes %s or more. `vasctk train "
            "experiment=quickstart` learns in minutes, and budget=cpu scales any preset down",
            c.obs.image_size,
            c.algo.batch_size,
            c.train.total_steps,
            updates,
            takes,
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
        from .train.collectors import learner_threads_for

        c.train.learner_threads = learner_threads_for(c.train, cores // jobs)
        log.info(
            "%d parallel jobs on %d cores: %d learner thread(s) each",
            jobs,
            cores,
            c.train.learner_threads,
        )


def _eval(c: C.EvalCommand) -> None:
    from .evaluation.command import evaluate_run, evaluate_scripted
    from .evaluation.policies import SCRIPTED
    from .phantoms import PhantomError
    from .recordings import RecordingError
    from .runs.checkpoint import CheckpointError

    errors = (CheckpointError, PhantomError, RecordingError, ValueError, *_robot_errors())
    with _exit_2_on(*errors):
        if c.run:
            evaluate_run(c.run, _experiment_overrides(C.EvalCommand), video=c.video)
        elif c.policy:
            evaluate_scripted(c, c.policy, _run_dir(), video=c.video)
        else:
            raise ValueError(
                "vasctk eval needs run=<run dir or checkpoint .pt> or a scripted "
                f"policy={'|'.join(SCRIPTED)}"
            )


def _record(c: C.RecordCommand) -> None:
    from .evaluation.policies import agent_policy, scripted
    from .evaluation.recorder import record
    from .recordings import RecordingError
    from .runs.artifacts import load_agent
    from .runs.checkpoint import CheckpointError

    with _exit_2_on(RecordingError, CheckpointError, ValueError, *_robot_errors()):
        if not c.out:
            raise ValueError("vasctk record needs out=<recording folder>")
        discrete = c.action.kind == "discrete"
        if c.policy.startswith("checkpoint:"):  # the run's best checkpoint (last if none)
            agent, _ = load_agent(Path(c.policy.split(":", 1)[1]), "best")
            policy = agent_policy(agent, discrete)
        else:
            policy = scripted(c.policy, discrete, seed=c.seed)
        record(c, Path(c.out), policy, c.episodes)


def _robot_emulate(c: C.RobotEmulateCommand) -> None:
    import signal

    from . import phantoms
    from .robot.emulator import RobotEmulator

    emulator = RobotEmulator(phantoms.load(c.phantom), c.emulator, c.backend.simulated_wire())

    def stop(signum, frame):  # SIGTERM ends the emulator as Ctrl-C does
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, stop)
    sys.stdout.write(json.dumps(emulator.endpoint(), indent=2) + "\n")
    sys.stdout.flush()
    try:
        emulator.serve()
    except KeyboardInterrupt:
        log.info("emulator stopped")


def _robot_calibrate(c: C.RobotCalibrateCommand) -> None:
    from .phantoms import PhantomError, pixel_pair
    from .robot.calibration import CalibrationError, calibrate
    from .robot.camera import Camera, CameraError

    k = c.calibrate
    source = c.backend.camera_source()
    roi, outset, targets, width = k.roi, k.outset_px, k.targets_px, k.plate_width_mm
    plate = k.plate
    with _exit_2_on(CalibrationError, CameraError, PhantomError, ValueError, OSError):
        if k.endpoint:
            ep = json.loads(Path(k.endpoint).read_text())
            source = source or ep["camera"]
            roi, outset = roi or ep["roi"], outset or ep["outset_px"]
            targets, width = targets or ep["targets_px"], ep.get("plate_width_mm", width)
            plate = plate or ep.get("plate", "")
        if not source or not roi or not outset or not targets:
            raise CalibrationError(
                "vasctk robot calibrate needs backend=serial backend.camera=<source> "
                "calibrate.roi=[x,y,w,h] calibrate.outset_px=[c,r] calibrate.targets_px=[[c,r]] "
                "(or calibrate.endpoint=<emulator endpoint file>)"
            )
        targets = [pixel_pair(t, f"calibrate.targets_px[{i}]") for i, t in enumerate(targets)]
        out = Path(c.out) if c.out else _run_dir() / "calibration"
        frame = Camera.snapshot(source)
        cal, overlay = calibrate(
            frame, roi, outset, targets, width, out, plate=plate or "calibrated"
        )
        tree = cal.phantom()
        log.info(
            "calibration of plate '%s' -> %s (correct path %.1f mm, %d targets); check %s",
            cal.plate, out, tree.correct_path(0).length, len(tree.targets), overlay,
        )  # fmt: skip


def _robot_check(c: C.RobotCheckCommand) -> None:
    from .robot.check import check_robot

    with _exit_2_on(ValueError, *_robot_errors()):
        check_robot(c.backend)


def _report(c: C.ReportCommand) -> int:
    from .report import build_report

    paths = [Path(p) for p in c.paths]
    if c.summary:
        from .report.summary import SummaryError, write_summary

        with _exit_2_on(SummaryError, FileNotFoundError):
            for written in write_summary(paths[0], Path(c.readme)):
                log.info("results table -> %s", written)
        return 0
    out = Path(c.out) if c.out else paths[0] / "report"
    with _exit_2_on(FileNotFoundError):
        build_report(paths, out, note=c.note, archive=c.archive)
    return 0


def _export(c: C.ExportCommand) -> int:
    from .export import export
    from .runs.checkpoint import CheckpointError

    with _exit_2_on(CheckpointError, ValueError, RuntimeError):
        export(Path(c.run), c.format, c.checkpoint, Path(c.out) if c.out else None)
    return 0


def _record_info(c: C.RecordInspectCommand) -> int:
    from .recordings import Recording, RecordingError

    with _exit_2_on(RecordingError):
        sys.stdout.write(json.dumps(Recording(Path(c.path)).info(), indent=2) + "\n")
    return 0


def _record_repair(c: C.RecordInspectCommand) -> int:
    from .recordings import Recording, RecordingError

    with _exit_2_on(RecordingError):
        done = Recording(Path(c.path)).repair()
    for why in done["rejected"]:
        log.error("not listed: %s", why)
    log.info(
        "%s/index.jsonl rebuilt: %d episodes that verify are listed, %d files left out%s",
        c.path, done["listed"], len(done["rejected"]),
        " (the old index: index.jsonl.bak)" if (Path(c.path) / "index.jsonl.bak").exists() else "",
    )  # fmt: skip
    return 0 if done["listed"] else 2


def _record_check(c: C.RecordInspectCommand) -> int:
    from .recordings import Recording, RecordingError

    with _exit_2_on(RecordingError):
        rec = Recording(Path(c.path))
        problems = rec.check()
    for p in problems:
        log.error("%s", p)
    log.info("%s: %d episodes checked, %d problems", c.path, len(rec), len(problems))
    return 1 if problems else 0


# ---------------------------------------------------------------------- the table


@dataclass(frozen=True)
class Command:
    """One command: its words, what it runs, the schema of its config node and its help.

    ``run_dir``: it runs an experiment in a Hydra run directory (logs, ``.hydra/``, sweeps
    with ``-m``); otherwise it reads results and composes its node alone. ``one_job``: an
    experiment preset's seed sweep does not apply (it would repeat the same episodes).
    ``positional``: the key that words without ``=`` fill (report's paths). ``needs``: the
    key that must be given, and what to give (the commands that read results).
    ``writes_elsewhere``: its results go to a place of their own, so no run directory is
    made just for its log: always (True), or when this key is given (``out``, ``run``)."""

    words: tuple[str, ...]
    run: Callable[[Any], int | None]
    schema: type
    help: str
    run_dir: bool = True
    one_job: bool = False
    positional: str | None = None
    needs: tuple[str, str] | None = None
    writes_elsewhere: bool | str = False

    @property
    def name(self) -> str:
        return " ".join(self.words)

    def usage(self) -> str:
        """The schema docstring's first ``vasctk ...`` span, else the command's name."""
        spans = (self.schema.__doc__ or "").split("``")[1::2]
        shown = next((s for s in spans if s.startswith(f"vasctk {self.name}")), None)
        return f"usage: {shown or 'vasctk ' + self.name + ' [key=value ...]'}"


COMMANDS: list[Command] = [
    Command(("phantom", "show"), _phantom_show, C.PhantomShowCommand,
            "draw a phantom with its correct path (PNG) [out=FILE]", writes_elsewhere="out"),
    Command(("phantom", "list"), _phantom_list, C.PhantomListCommand, "list the phantoms",
            writes_elsewhere=True),
    Command(("rollout",), _rollout, C.RolloutCommand,
            "run the env with a scripted policy=random|forward|... episodes=N (PNG + CSV)"),
    Command(("train",), _train, C.TrainCommand,
            "train an agent (DSAC-AE, SAC-Discrete, SAC); resume=<run dir> continues"),
    Command(("eval",), _eval, C.EvalCommand,
            "evaluate run=<dir> or a scripted policy=expert|forward|... (eval=paper|split)",
            one_job=True, writes_elsewhere="run"),
    Command(("report",), _report, C.ReportCommand,
            "report on run / multirun dirs [out=DIR] [note=TEXT] [archive=true]",
            run_dir=False, positional="paths",
            needs=("paths", "the run or multirun directories to report on")),
    Command(("export",), _export, C.ExportCommand,
            "run=<dir> format=torchscript|onnx [checkpoint=best] [out=FILE]", run_dir=False,
            needs=("run", "run=<run dir>")),
    Command(("record",), _record, C.RecordCommand,
            "record episodes: policy=random|...|checkpoint:<run> episodes=N out=DIR",
            one_job=True, writes_elsewhere=True),
    Command(("record", "info"), _record_info, C.RecordInspectCommand,
            "summarise a recording folder", run_dir=False, positional="path",
            needs=("path", "the recording folder")),
    Command(("record", "check"), _record_check, C.RecordInspectCommand,
            "validate a recording folder", run_dir=False, positional="path",
            needs=("path", "the recording folder")),
    Command(("record", "repair"), _record_repair, C.RecordInspectCommand,
            "rebuild a recording's index from the episodes that verify", run_dir=False,
            positional="path", needs=("path", "the recording folder")),
    Command(("robot", "emulate"), _robot_emulate, C.RobotEmulateCommand,
            "a robot emulator on a pseudo-terminal, with a camera stream",
            writes_elsewhere=True),
    Command(("robot", "calibrate"), _robot_calibrate, C.RobotCalibrateCommand,
            "camera calibration from a reference frame (+ overlay PNG)",
            writes_elsewhere="out"),
    Command(("robot", "check"), _robot_check, C.RobotCheckCommand,
            "connect, report firmware and telemetry, bounded motion test",
            writes_elsewhere=True),
]  # fmt: skip

USAGE = (
    "usage: vasctk <command> [key=value ...] [-m] [--cfg job]\n\ncommands:\n"
    + "".join(f"  {c.name:<18}  {c.help}\n" for c in COMMANDS)
    + """
Every command takes Hydra-style key=value arguments: its own (run=, out=, ...) and, for
those that run an experiment, the config groups phantom, backend, obs, action, reward,
algo, eval, experiment, budget (budget=cpu: the studies scaled down for a CPU; it brings
conf/budget_recipe/ and conf/budget_phantom/ with it).
Any command runs on the real robot with backend=serial (docs/robot.md).
Examples: vasctk phantom show phantom=fig8
          vasctk rollout obs=state action=continuous episodes=5
          vasctk train --cfg job algo=dsac_ae reward=dense
"""
)


HYDRA_LOG_FORMAT = "[%(asctime)s][%(name)s][%(levelname)s] - %(message)s"


def _keys_of_type(schema: type, kind: type) -> set[str]:
    return {f.name for f in dataclasses.fields(schema) if f.type in (kind, kind.__name__)}


def _strict_switches(schema: type, args: list[str]) -> str | None:
    """A command's own switches take true or false (OmegaConf would read ``yes`` too)."""
    switches = _keys_of_type(schema, bool)
    for a in args:
        key, eq, value = a.partition("=")
        if eq and key in switches and value.lower() not in ("true", "false"):
            return f"{key}={value}: use true or false"
    return None


class _Terminated(KeyboardInterrupt):
    """SIGTERM outside training, unwound as Ctrl-C is."""


def _labelled_by_calibration(c):
    """A robot's runs and recordings are labelled with the plate its calibration was made on, not
    with the ``phantom`` default (a ``phantom=`` that contradicts it is refused while composing:
    [`vasctk.config.validate.plate_problem`][vasctk.config.validate.plate_problem])."""
    backend = getattr(c, "backend", None)
    plate = backend.calibrated_plate() if backend is not None else None
    if plate is not None:
        c.phantom.name = plate
    return c


def _terminated(signum, frame) -> None:
    raise _Terminated


def _hydra(cmd: Command, args: list[str]) -> int:
    from .config.validate import ConfigError, validate

    def guarded(node: DictConfig) -> None:  # a value out of range ends every command alike
        # SIGTERM (a scheduler, `kill`) unwinds as Ctrl-C does, so a command driving the
        # robot sends STOP at once instead of leaving its last move to expire
        in_main = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGTERM, _terminated) if in_main else None
        try:
            with _exit_2_on(ConfigError):
                cmd.run(_labelled_by_calibration(validate(OmegaConf.to_object(node))))
        except _Terminated:
            log.warning("terminated (SIGTERM): stopped, the robot sent STOP if one was driven")
            raise SystemExit(143) from None
        except KeyboardInterrupt:  # Ctrl-C outside training (which saves and exits itself)
            log.warning("interrupted (Ctrl-C): stopped")
            raise SystemExit(130) from None
        finally:
            if in_main:
                signal.signal(signal.SIGTERM, previous)

    register_configs(cmd.schema)
    sys.argv = [f"vasctk-{'-'.join(cmd.words)}", *args]
    try:
        hydra.main(version_base=None, config_path=str(CONF_DIR), config_name="config")(guarded)()
    except SystemExit as e:
        return int(e.code or 0)
    return 0


def _alone(cmd: Command, args: list[str]) -> int:
    """A command that reads results: its node composed by Hydra from ``args`` alone, no run
    directory, plain logging."""
    from hydra import compose, initialize
    from hydra.core.config_store import ConfigStore

    from .config.validate import ConfigError, validate

    if any(a in ("-h", "--help") for a in args):
        keys = "".join(f"  {k}={v!r}\n" for k, v in dataclasses.asdict(cmd.schema()).items())
        sys.stdout.write(f"{cmd.usage()}\n\n{cmd.help}\nkeys and their defaults:\n{keys}")
        return 0
    plain = "%(message)s" if cmd.words[0] == "record" else None  # record info prints JSON
    logging.basicConfig(level=logging.INFO, format=plain or HYDRA_LOG_FORMAT)
    bare = [a for a in args if "=" not in a and not a.startswith("-")]
    if bare and cmd.positional is None:
        return _usage_error(cmd, f"unexpected argument(s) {' '.join(bare)}")
    overrides = [a for a in args if a not in bare]
    if bare:
        quoted = [_quote(b) for b in bare]
        value = f"[{','.join(quoted)}]" if cmd.positional == "paths" else quoted[0]
        if cmd.positional != "paths" and len(bare) > 1:
            return _usage_error(cmd, f"one {cmd.positional}, not {len(bare)}")
        overrides.append(f"{cmd.positional}={value}")
    problem = _strict_switches(cmd.schema, overrides)
    if problem:
        return _usage_error(cmd, problem)
    overrides = _quote_text(cmd.schema, overrides)
    name = f"command_{cmd.schema.__name__}"
    ConfigStore.instance().store(name=name, node=cmd.schema)
    try:
        with initialize(version_base=None, config_path=None):
            c = validate(OmegaConf.to_object(compose(config_name=name, overrides=overrides)))
    except (HydraException, OmegaConfBaseException, ConfigError) as e:
        # the first lines: Hydra's "To append to your config use +key=..." would add a key
        # the command ignores
        why = [str(e).splitlines()[0]] + ([str(e.__cause__).splitlines()[0]] if e.__cause__ else [])
        return _usage_error(cmd, " ".join(why))
    if cmd.needs and not getattr(c, cmd.needs[0]):
        return _usage_error(cmd, f"give {cmd.needs[1]}")
    return int(cmd.run(c) or 0)


def _quote_text(schema: type, overrides: list[str]) -> list[str]:
    """A text value as the shell passed it (``note=tiny budget, not the paper's``): quoted for
    Hydra, whose grammar would read the comma as a sweep and the apostrophe as a quote. The
    commands that read results run one job, so their text keys never sweep."""
    text = _keys_of_type(schema, str)
    out = []
    for o in overrides:
        key, eq, value = o.partition("=")
        quoted = value[:1] in ("'", '"')
        out.append(f"{key}={_quote(value)}" if eq and key in text and not quoted else o)
    return out


def _quote(value: str) -> str:
    return "'" + value.replace("\\", "\\\\").replace("'", "\\'") + "'"


def _usage_error(cmd: Command, problem: str) -> int:
    sys.stderr.write(f"vasctk {cmd.name}: {problem}\n{cmd.usage()}\n")
    return 2


def _sweeps(args: list[str]) -> bool:
    """The command line asks for a sweep (``-m``) or sets Hydra's mode itself."""
    return any(a in ("-m", "--multirun") or a.startswith("hydra.mode=") for a in args)


def _one_job(args: list[str]) -> list[str]:
    """One job unless the command line asks for a sweep: an experiment preset's seed sweep
    (hydra.mode=MULTIRUN) is for training; under `vasctk eval policy=expert` or `record` it
    ran the same episodes once per seed."""
    if _sweeps(args):
        return args
    return [*args, "hydra.mode=RUN"]


def _without_a_run_dir(cmd: Command, args: list[str]) -> list[str]:
    """A command whose results go elsewhere logs to the console only and leaves no
    ``outputs/<date>/<time>/`` folder behind; a sweep, or a ``hydra.run.dir=`` given on the
    command line, keeps Hydra's directories."""
    given = {_key(a) for a in args if "=" in a}
    elsewhere = cmd.writes_elsewhere is True or (
        isinstance(cmd.writes_elsewhere, str) and cmd.writes_elsewhere in given
    )
    if not elsewhere or _sweeps(args) or "hydra.run.dir" in given:
        return args
    return [*args, "hydra.run.dir=.", "hydra.output_subdir=null", "hydra/job_logging=stdout"]


def _find(argv: list[str]) -> tuple[Command | None, list[str], str | None]:
    """The command the first words name (the longest match), the rest, and what is wrong."""
    for n in (2, 1):
        for cmd in COMMANDS:
            if tuple(argv[:n]) == cmd.words:
                return cmd, argv[n:], None
    group = [c for c in COMMANDS if c.words[0] == argv[0]]
    if not group:
        return None, [], f"vasctk: unknown command '{argv[0]}'\n\n{USAGE}"
    if argv[0] == "phantom" and (len(argv) == 1 or "=" in argv[1] or argv[1].startswith("-")):
        return group[0], argv[1:], None  # `vasctk phantom phantom=fig8`: show
    actions = "|".join(c.words[1] for c in group if len(c.words) > 1)
    if len(argv) > 1 and "=" not in argv[1]:
        return None, [], f"vasctk {argv[0]}: unknown action '{argv[1]}' (use {actions})\n"
    return None, [], f"usage: vasctk {argv[0]} {actions} [key=value ...]\n"


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    # TorchRL logs every storage it allocates at INFO; RL_LOGGING_LEVEL=INFO brings it back
    os.environ.setdefault("RL_LOGGING_LEVEL", "WARNING")
    if not argv or argv[0] in ("-h", "--help", "help"):
        sys.stdout.write(USAGE)
        return 0
    cmd, rest, problem = _find(argv)
    if cmd is None:
        sys.stderr.write(problem or "")
        return 2
    if not cmd.run_dir:
        return _alone(cmd, rest)
    problem = _strict_switches(cmd.schema, rest)
    if problem:
        return _usage_error(cmd, problem)
    if cmd.words == ("train",):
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
    rest = _without_a_run_dir(cmd, rest)
    return _hydra(cmd, _one_job(rest) if cmd.one_job else rest)


if __name__ == "__main__":
    raise SystemExit(main())
