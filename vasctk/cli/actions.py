"""What each command does, given its typed node (the command line's reading of its
arguments is in [`vasctk.cli.entry`][vasctk.cli.entry])."""

from __future__ import annotations

import json
import logging
import os
import sys
from contextlib import contextmanager
from pathlib import Path

from hydra.core.hydra_config import HydraConfig

from ..config import commands as C
from ..config.compose import override_key as _key

log = logging.getLogger("vasctk")


def hydra_run_dir() -> Path:
    """The running command's Hydra run directory."""
    return Path(HydraConfig.get().runtime.output_dir)


def _experiment_overrides(schema: type) -> list[str]:
    """This command line's overrides of the experiment: the command's own keys aside."""
    own = C.own_keys(schema)
    return [o for o in HydraConfig.get().overrides.task if _key(o).split(".")[0] not in own]


@contextmanager
def exit_2_on(*errors: type[Exception]):
    """A user's mistake (bad path, checkpoint, config) ends the command with its message and
    status 2, not a traceback."""
    try:
        yield
    except errors as e:
        log.error("%s", e)
        raise SystemExit(2) from e


def _robot_errors() -> tuple[type[Exception], ...]:
    """What a real robot's link, camera or calibration raises: the user's to fix."""
    from ..robot.calibration import CalibrationError
    from ..robot.camera import CameraError
    from ..robot.driver import RobotFault, RobotLinkError

    return RobotLinkError, RobotFault, CameraError, CalibrationError


# ---------------------------------------------------------------------- the commands


def phantom_show(c: C.PhantomShowCommand) -> None:
    from .. import phantoms
    from ..phantoms.render import show_phantom

    with exit_2_on(phantoms.PhantomError):
        tree = phantoms.load(c.phantom)
    out = Path(c.out) if c.out else hydra_run_dir() / f"phantom_{tree.name}.png"
    show_phantom(tree, out, target_index=c.phantom.target)
    log.info(
        "phantom %s: correct path %.1f mm, %d targets -> %s",
        tree.name,
        tree.correct_path(c.phantom.target).length,
        len(tree.targets),
        out,
    )


def phantom_list(c: C.PhantomListCommand) -> None:
    from ..phantoms import ANATOMY_SETS, anatomy_set, available, members

    log.info("phantoms: %s, mask", ", ".join(available()))
    for name in ANATOMY_SETS:
        kept = anatomy_set(name)
        dropped = len(members(name)) - len(kept)
        note = f" ({dropped} left out: no target reached at certification)" if dropped else ""
        log.info("anatomy set %-11s: %s%s", name, ", ".join(kept), note)


def rollout(c: C.RolloutCommand) -> None:
    from ..rollout import run_rollout

    with exit_2_on(ValueError):
        run_rollout(c, hydra_run_dir(), c.policy, c.episodes)


RESUMABLE = ("train.", "device=")


def train(c: C.TrainCommand) -> None:
    from ..phantoms import PhantomError
    from ..recordings import RecordingError
    from ..runs.artifacts import load_run_config, write_run_record
    from ..runs.checkpoint import CheckpointError
    from ..train.trainer import Trainer, TrainingError

    errors = (TrainingError, CheckpointError, PhantomError, RecordingError, ValueError)
    with exit_2_on(*errors, *_robot_errors()):
        overrides, resume = _experiment_overrides(C.TrainCommand), bool(c.resume)
        if resume:
            # the run's own config plus this command's train.* and device overrides, so a
            # resumed run can be given more steps or another device, not another experiment
            run_dir = Path(c.resume)
            c = load_run_config(run_dir, [o for o in overrides if o.startswith(RESUMABLE)])
        else:
            run_dir = hydra_run_dir()
            log.info("%s -> %s", _summary(c), run_dir)
            _warn_if_the_papers_full_budget(c)
        experiment = C.experiment_of(c)  # what the run saves: before the cores are shared
        _share_cores_among_parallel_jobs(c)
        trainer = Trainer(c, run_dir, resume=resume)  # refuses a directory holding a run
        if not resume:  # after the trainer claimed the directory: .hydra/ may be another's
            write_run_record(run_dir, experiment, overrides)
        trainer.run()


def _summary(c: C.TrainCommand) -> str:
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


def _warn_if_the_papers_full_budget(c: C.TrainCommand) -> None:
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


def _share_cores_among_parallel_jobs(c: C.TrainCommand) -> None:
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
        from ..train.collectors import learner_threads_for

        c.train.learner_threads = learner_threads_for(c.train, cores // jobs)
        log.info(
            "%d parallel jobs on %d cores: %d learner thread(s) each",
            jobs,
            cores,
            c.train.learner_threads,
        )


def eval(c: C.EvalCommand) -> None:
    from ..evaluation.command import evaluate_run, evaluate_scripted
    from ..evaluation.policies import SCRIPTED
    from ..phantoms import PhantomError
    from ..recordings import RecordingError
    from ..runs.checkpoint import CheckpointError

    errors: tuple[type[Exception], ...] = (
        CheckpointError,
        PhantomError,
        RecordingError,
        ValueError,
    )
    with exit_2_on(*errors, *_robot_errors()):
        if c.run:
            evaluate_run(c.run, _experiment_overrides(C.EvalCommand), video=c.video)
        elif c.policy:
            evaluate_scripted(c, c.policy, hydra_run_dir(), video=c.video)
        else:
            raise ValueError(
                "vasctk eval needs run=<run dir or checkpoint .pt> or a scripted "
                f"policy={'|'.join(SCRIPTED)}"
            )


def record(c: C.RecordCommand) -> None:
    from ..evaluation.policies import agent_policy, scripted
    from ..evaluation.recorder import record
    from ..recordings import RecordingError
    from ..runs.artifacts import load_agent
    from ..runs.checkpoint import CheckpointError

    with exit_2_on(RecordingError, CheckpointError, ValueError, *_robot_errors()):
        if not c.out:
            raise ValueError("vasctk record needs out=<recording folder>")
        discrete = c.action.kind == "discrete"
        if c.policy.startswith("checkpoint:"):  # the run's best checkpoint (last if none)
            agent, _ = load_agent(Path(c.policy.split(":", 1)[1]), "best")
            policy = agent_policy(agent, discrete)
        else:
            policy = scripted(c.policy, discrete, seed=c.seed)
        record(c, Path(c.out), policy, c.episodes)


def robot_emulate(c: C.RobotEmulateCommand) -> None:
    import signal

    from .. import phantoms
    from ..robot.emulator import RobotEmulator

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


def robot_calibrate(c: C.RobotCalibrateCommand) -> None:
    from ..phantoms import PhantomError, pixel_pair
    from ..robot.calibration import CalibrationError, calibrate
    from ..robot.camera import Camera, CameraError

    k = c.calibrate
    source = c.backend.camera_source()
    roi, outset, targets, width = k.roi, k.outset_px, k.targets_px, k.plate_width_mm
    plate = k.plate
    with exit_2_on(CalibrationError, CameraError, PhantomError, ValueError, OSError):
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
        out = Path(c.out) if c.out else hydra_run_dir() / "calibration"
        frame = Camera.snapshot(source)
        cal, overlay = calibrate(
            frame, roi, outset, targets, width, out, plate=plate or "calibrated"
        )
        tree = cal.phantom()
        log.info(
            "calibration of plate '%s' -> %s (correct path %.1f mm, %d targets); check %s",
            cal.plate, out, tree.correct_path(0).length, len(tree.targets), overlay,
        )  # fmt: skip


def robot_check(c: C.RobotCheckCommand) -> None:
    from ..robot.check import check_robot

    with exit_2_on(ValueError, *_robot_errors()):
        check_robot(c.backend)


def report(c: C.ReportCommand) -> int:
    from ..report import build_report

    paths = [Path(p) for p in c.paths]
    if c.summary:
        from ..report.summary import SummaryError, write_summary

        with exit_2_on(SummaryError, FileNotFoundError):
            for written in write_summary(paths[0], Path(c.readme)):
                log.info("results table -> %s", written)
        return 0
    out = Path(c.out) if c.out else paths[0] / "report"
    with exit_2_on(FileNotFoundError):
        build_report(paths, out, note=c.note, archive=c.archive)
    return 0


def export(c: C.ExportCommand) -> int:
    from ..export import export
    from ..runs.checkpoint import CheckpointError

    with exit_2_on(CheckpointError, ValueError, RuntimeError):
        export(Path(c.run), c.format, c.checkpoint, Path(c.out) if c.out else None)
    return 0


def record_info(c: C.RecordInspectCommand) -> int:
    from ..recordings import Recording, RecordingError

    with exit_2_on(RecordingError):
        sys.stdout.write(json.dumps(Recording(Path(c.path)).info(), indent=2) + "\n")
    return 0


def record_repair(c: C.RecordInspectCommand) -> int:
    from ..recordings import Recording, RecordingError

    with exit_2_on(RecordingError):
        done = Recording(Path(c.path)).repair()
    for why in done["rejected"]:
        log.error("not listed: %s", why)
    log.info(
        "%s/index.jsonl rebuilt: %d episodes that verify are listed, %d files left out%s",
        c.path, done["listed"], len(done["rejected"]),
        " (the old index: index.jsonl.bak)" if (Path(c.path) / "index.jsonl.bak").exists() else "",
    )  # fmt: skip
    return 0 if done["listed"] else 2


def record_check(c: C.RecordInspectCommand) -> int:
    from ..recordings import Recording, RecordingError

    with exit_2_on(RecordingError):
        rec = Recording(Path(c.path))
        problems = rec.check()
    for p in problems:
        log.error("%s", p)
    log.info("%s: %d episodes checked, %d problems", c.path, len(rec), len(problems))
    return 1 if problems else 0
