"""How a command's arguments reach it.

The commands that run an experiment go through Hydra's application entry, the call
``@hydra.main`` makes, given this command line's arguments (after the command's words)
instead of ``sys.argv``, and a primary config of the command's own: ``conf/config.yaml``
with the command's node chosen as the root schema (``schema/command=<command>``,
``vasctk/config/store.py``) and the command's Hydra settings. Hydra parses the rest
(``key=value``, ``-m``, ``--cfg job``, ``--help``) as in any Hydra app.

The commands that read results (report, export, record info|check|repair) take a few keys
of their own: [`read_arguments`][vasctk.cli.entry.read_arguments] reads ``key=value`` words
and bare paths into the command's dataclass, each value as its field's type and text as
typed (no Hydra grammar, so ``note=tiny budget, not the paper's`` needs no quotes).
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import os
import signal
import sys
import threading
import typing
import warnings
from typing import TYPE_CHECKING, Any

from hydra._internal.utils import _run_hydra, get_args_parser
from hydra.core.config_store import ConfigStore
from hydra.types import RunMode
from omegaconf import DictConfig, OmegaConf

from .. import CONF_DIR
from ..config.compose import override_key
from ..config.fields import switch
from ..config.store import ROOT_GROUP, register_configs, register_root
from .actions import exit_2_on, log

if TYPE_CHECKING:
    from . import Command

# where a command's run directory goes when nothing else is said (``hydra.run.dir=`` on the
# command line chooses another); a sweep's jobs go under conf/config.yaml's hydra.sweep.dir
RUN_DIR = "outputs/${now:%Y-%m-%d}/${now:%H-%M-%S-%f}"
HYDRA_LOG_FORMAT = "[%(asctime)s][%(name)s][%(levelname)s] - %(message)s"


def _elsewhere(given: Any, mode: Any, hydra_overrides: Any, here: Any, there: Any) -> Any:
    """``here`` when a command's results go to the place a key of its names (``given``): in a
    single job whose run directory the command line does not choose; else ``there``."""
    chose = any(override_key(o) == "hydra.run.dir" for o in hydra_overrides or ())
    return here if given and mode == RunMode.RUN and not chose else there


def _if_given(value: Any, then: Any, otherwise: Any) -> Any:
    return then if value else otherwise


OmegaConf.register_new_resolver("vasctk.elsewhere", _elsewhere, replace=True)
OmegaConf.register_new_resolver("vasctk.if_given", _if_given, replace=True)


def primary_config(cmd: Command) -> dict[str, Any]:
    """The command's primary config: the experiment's tree under the command's node, and
    where its run directory, ``.hydra/`` and log go.

    A command whose results go elsewhere (``writes_elsewhere``: always, or when its ``out=``
    or ``run=`` is given) logs to the console only and leaves no ``outputs/<date>/<time>/``
    folder behind; a sweep, or a ``hydra.run.dir=`` given on the command line, keeps Hydra's
    directories. A command that ``continues`` a run (train's ``resume=``) logs into that
    run's directory, keeping its ``.hydra/``.
    A ``one_job`` command runs one job unless the command line asks for a sweep (``-m``): an
    experiment preset's seed sweep is for training; under ``vasctk eval policy=expert`` or
    ``record`` it ran the same episodes once per seed."""
    # the job is "cli" (its log cli.log), its help names the command
    hydra: dict[str, Any] = {
        "run": {"dir": RUN_DIR},
        "job": {"name": "cli"},
        "help": {"app_name": f"vasctk {cmd.name}"},
    }
    if cmd.one_job:
        hydra["mode"] = "RUN"
    elsewhere = cmd.writes_elsewhere
    given = "true" if elsewhere is True else f"${{{elsewhere}}}" if elsewhere else ""
    if given:
        where = f"{given},${{hydra.mode}},${{hydra.overrides.hydra}}"
        hydra["run"]["dir"] = f"${{vasctk.elsewhere:{where},.,'{RUN_DIR}'}}"
        hydra["output_subdir"] = f"${{vasctk.elsewhere:{where},null,.hydra}}"
        log_file = "'${hydra.runtime.output_dir}/${hydra.job.name}.log'"
        hydra["job_logging"] = {"handlers": {"file": {
            "filename": f"${{vasctk.elsewhere:{where},'{os.devnull}',{log_file}}}"}}}  # fmt: skip
    if cmd.continues:  # its run directory: the run this key names, whose .hydra/ is kept
        run = f"${{{cmd.continues}}}"
        hydra["run"]["dir"] = f"${{vasctk.if_given:{run},{run},'{RUN_DIR}'}}"
        hydra["output_subdir"] = f"${{vasctk.if_given:{run},.hydra_resume,.hydra}}"
    root = {f"override /{ROOT_GROUP}": register_root(cmd.schema)}
    return {"defaults": ["config", root, "_self_"], "hydra": hydra}


class _Terminated(KeyboardInterrupt):
    """SIGTERM outside training, unwound as Ctrl-C is."""


def _terminated(signum: int, frame: Any) -> None:
    raise _Terminated


def _labelled_by_calibration(c: Any) -> Any:
    """A robot's runs and recordings are labelled with the plate its calibration was made on, not
    with the ``phantom`` default (a ``phantom=`` that contradicts it is refused while composing:
    [`vasctk.config.validate.plate_problem`][vasctk.config.validate.plate_problem])."""
    backend = getattr(c, "backend", None)
    plate = backend.calibrated_plate() if backend is not None else None
    if plate is not None:
        c.phantom.name = plate
    return c


def _task(cmd: Command) -> typing.Callable[[DictConfig], None]:
    """What Hydra runs for each job: the command on its typed node."""
    from ..config.validate import ConfigError, validate

    def task(node: DictConfig) -> None:  # a value out of range ends every command alike
        # SIGTERM (a scheduler, `kill`) unwinds as Ctrl-C does, so a command driving the
        # robot sends STOP at once instead of leaving its last move to expire
        in_main = threading.current_thread() is threading.main_thread()
        previous = signal.signal(signal.SIGTERM, _terminated) if in_main else None
        try:
            with exit_2_on(ConfigError):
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

    return task


def run_experiment_command(cmd: Command, args: list[str]) -> int:
    """Run ``cmd`` through Hydra on ``args``; its exit status."""
    register_configs()
    name = f"vasctk_{cmd.key}"
    ConfigStore.instance().store(name=name, node=primary_config(cmd))
    parser = get_args_parser()
    parsed = parser.parse_args(args)
    # a one-job command given -m: the sweep the user asked for, without Hydra's warning that
    # the command's own hydra.mode=RUN gives way to it
    warnings.filterwarnings("ignore", message=r"(?s).*Running Hydra app with --multirun")
    try:
        _run_hydra(args=parsed, args_parser=parser, task_function=_task(cmd),
                   config_path=str(CONF_DIR), config_name=name)  # fmt: skip
    except SystemExit as e:
        return int(e.code or 0)
    return 0


# ---------------------------------------------------------------------- result readers


def _usage_error(cmd: Command, problem: str) -> int:
    sys.stderr.write(f"vasctk {cmd.name}: {problem}\n{cmd.usage()}\n")
    return 2


def _value(key: str, text: str, kind: Any) -> Any:
    """``text`` as a value of the field's type; ValueError naming the key and what it takes."""
    if kind is bool:
        return switch(key, text)
    if kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            raise ValueError(f"{key}={text}: give a number ({kind.__name__})") from None
    if typing.get_origin(kind) is list:
        return [t for t in text.strip("[]").split(",") if t]
    return text


def read_arguments(cmd: Command, args: list[str]) -> Any:
    """``args`` as ``cmd``'s node: ``key=value`` words set the schema's fields, bare words the
    ``positional`` key. Returns the node, or the exit status after ``--help`` or a problem
    (said on stderr with the usage)."""
    from ..config.validate import ConfigError, validate

    schema = cmd.schema
    types = typing.get_type_hints(schema)
    defaults = dataclasses.asdict(schema())
    keys = "".join(f"  {k}={v!r}\n" for k, v in defaults.items())
    parser = argparse.ArgumentParser(
        prog=f"vasctk {cmd.name}",
        usage=cmd.usage().removeprefix("usage: "),
        description=cmd.help,
        epilog=f"keys and their defaults:\n{keys}",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("arguments", nargs="*", metavar="key=value")
    try:
        words = parser.parse_args(args).arguments
    except SystemExit as e:  # --help, or an option it does not take
        return int(e.code or 0)
    plain = "%(message)s" if cmd.words[0] == "record" else None  # record info prints JSON
    logging.basicConfig(level=logging.INFO, format=plain or HYDRA_LOG_FORMAT)
    bare = [w for w in words if "=" not in w]
    if bare and cmd.positional is None:
        return _usage_error(cmd, f"unexpected argument(s) {' '.join(bare)}")
    if bare and cmd.positional != "paths" and len(bare) > 1:
        return _usage_error(cmd, f"one {cmd.positional}, not {len(bare)}")
    values: dict[str, Any] = {}
    try:
        for word in (w for w in words if "=" in w):
            key, _, text = word.partition("=")
            if key not in types:
                raise ValueError(
                    f"Key '{key}' not in '{schema.__name__}': vasctk {cmd.name} takes "
                    + ", ".join(f"{k}=" for k in types)
                )
            values[key] = _value(key, text, types[key])
        if bare and cmd.positional is not None:
            values[cmd.positional] = bare if cmd.positional == "paths" else bare[0]
        node = validate(schema(**values))
    except (ValueError, ConfigError) as e:
        return _usage_error(cmd, str(e))
    if cmd.needs and not getattr(node, cmd.needs[0]):
        return _usage_error(cmd, f"give {cmd.needs[1]}")
    return node
