"""Refuse a config that cannot run while it is composed, before Hydra writes anything.

Hydra creates the run (or sweep) directory before it calls a command, so a check made by
the command itself leaves an empty run folder behind and, for training, comes after the
learner's imports (seconds). This callback runs on Hydra's ``on_run_start`` and
``on_multirun_start``, between composition and the first directory: it checks every job of
a sweep (each one's overrides composed as the sweeper will compose them) with
[`validate`][vasctk.config.validate.validate] and, for ``vasctk train``,
[`training_problems`][vasctk.config.validate.training_problems], and ends the command with status 2
and the reasons.
"""

from __future__ import annotations

import copy
import dataclasses
import sys
import typing
from pathlib import Path
from typing import Any

from hydra import compose
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import HydraException
from hydra.experimental.callback import Callback
from omegaconf import DictConfig, OmegaConf, open_dict, read_write

from .commands import TrainCommand, own_keys
from .compose import override_key
from .fields import switch
from .schema import Config
from .validate import ConfigError, plate_problem, training_problems, validate


def problems_of(node: DictConfig, overrides: list[str]) -> list[str]:
    """What is wrong with one composed job (the ``hydra`` node aside) given with
    ``overrides``, or nothing."""
    if "hydra" in node:  # the run's own config; a job composed for a sweep has none
        node = copy.deepcopy(node)
        with read_write(node), open_dict(node):
            del node["hydra"]
    try:
        cfg = validate(OmegaConf.to_object(node))
    except ConfigError as e:
        return [str(e)]
    problems = [p for p in [plate_problem(cfg, overrides), _loose_switch(cfg, overrides)] if p]
    if isinstance(cfg, TrainCommand) and cfg.resume and not _is_a_run(cfg.resume):
        problems.append(
            f"resume={cfg.resume}: no checkpoints/last.pt there; give the directory of a run "
            "that was started with `vasctk train`"
        )
    elif isinstance(cfg, TrainCommand):
        problems += training_problems(cfg, resume=bool(cfg.resume))
    return problems


def _is_a_run(path: str) -> bool:
    return (Path(path) / "checkpoints" / "last.pt").is_file()


def _loose_switch(cfg: Config, overrides: list[str]) -> str | None:
    """A command's own switches take true or false (OmegaConf would read ``yes`` too)."""
    schema = type(cfg)
    hints = typing.get_type_hints(schema)
    own = own_keys(schema)
    switches = {f.name for f in dataclasses.fields(cfg) if hints[f.name] is bool and f.name in own}
    for o in overrides:
        key, eq, value = o.partition("=")
        if eq and override_key(o) in switches:
            try:
                switch(key, value)
            except ValueError as e:
                return str(e)
    return None


def sweep_jobs(config: DictConfig) -> list[list[str]]:
    """Each job's overrides as Hydra's basic sweeper will launch them: the preset's
    ``hydra.sweeper.params`` and the command line's sweeps, expanded."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper

    params = [f"{k}={v}" for k, v in (config.hydra.sweeper.get("params") or {}).items()]
    arguments = params + list(config.hydra.overrides.task)
    parsed = OverridesParser.create().parse_overrides(arguments)
    return [job for batch in BasicSweeper.split_arguments(parsed, None) for job in batch]


class RefuseBeforeWriting(Callback):
    """``hydra.callbacks.refuse`` in ``conf/config.yaml``."""

    def on_run_start(self, config: DictConfig, **kwargs: Any) -> None:
        _refuse(problems_of(config, list(config.hydra.overrides.task)), None, config)

    def on_multirun_start(self, config: DictConfig, **kwargs: Any) -> None:
        seen: set[tuple[str, ...]] = set()
        for job in sweep_jobs(config):
            if tuple(job) in seen:
                continue
            seen.add(tuple(job))
            try:
                node = compose(config_name=config.hydra.job.config_name, overrides=job)
            except HydraException as e:  # the sweeper would fail on this job later
                _refuse([str(e).replace("\n", " ")], job, config)
            problems = problems_of(node, job)
            if problems:
                _refuse(problems, job, config)


def _refuse(problems: list[str], job: list[str] | None, config: DictConfig) -> None:
    if not problems:
        return
    where = f" (the sweep's job {' '.join(job)})" if job else ""
    # each command's primary config names it in its help (vasctk/cli/entry.py)
    name = str(config.hydra.help.app_name or "")
    command = name if name.startswith("vasctk") else "vasctk"
    sys.stderr.write(f"{command}: {'; '.join(problems)}{where}\nnothing was written\n")
    raise SystemExit(2)  # not an Exception: Hydra would print it as a crash
