"""Each command's own config node: its arguments, typed, beside (not inside) the experiment.

A command that runs an experiment (train, eval, record, rollout, phantom, robot) composes
``conf/config.yaml`` under a schema that extends [`Config`][vasctk.config.schema.Config] with
its arguments, so ``vasctk eval run=<dir> video=true`` is checked like any key and the
experiment's own config (what a run saves and reloads) holds none of them. The tools that
read results (report, export, record info|check) read their node from the command line alone
(``vasctk.cli``'s key=value reader).
"""

from __future__ import annotations

import copy
from dataclasses import dataclass, field, fields
from typing import Any, Literal

from .backends import EmulatorConfig
from .fields import (
    AT_LEAST_1,
    choices,
    ranged,
)
from .schema import Config


@dataclass
class TrainCommand(Config):
    """``vasctk train``: ``resume=<run dir>`` continues that run (its own config, this
    command's ``train.*`` and ``device``)."""

    resume: str = ""


@dataclass
class EvalCommand(Config):
    """``vasctk eval``: ``run=<run dir or checkpoint .pt>`` or a scripted ``policy``;
    ``video=true`` writes episode videos next to the tables."""

    run: str = ""
    policy: str = ""  # forward | backward | random | forward_turning | expert
    video: bool = False


@dataclass
class RecordCommand(Config):
    """``vasctk record``: ``episodes`` episodes of ``policy`` (a scripted one or
    ``checkpoint:<run dir>``) into the recording folder ``out``."""

    policy: str = "random"
    episodes: int = ranged(10, AT_LEAST_1)
    out: str = ""


@dataclass
class RolloutCommand(Config):
    """``vasctk rollout``: drive the env with a scripted policy and look at what it did."""

    policy: str = "random"
    episodes: int = ranged(3, AT_LEAST_1)


@dataclass
class PhantomShowCommand(Config):
    """``vasctk phantom show``: the phantom and its correct path as a PNG at ``out``
    (default: in the run directory)."""

    out: str = ""


@dataclass
class PhantomListCommand(Config):
    """``vasctk phantom list``: the built-in phantoms and the anatomy sets."""


@dataclass
class RobotEmulateCommand(Config):
    """``vasctk robot emulate``: a robot emulator on a pseudo-terminal, with a camera."""

    emulator: EmulatorConfig = field(default_factory=EmulatorConfig)


@dataclass
class CalibrateConfig:
    """The plate's ROI [x, y, width, height] in the camera frame, outset and targets
    [column, row] inside the ROI. ``endpoint``: take camera, ROI, outset and targets from a
    running emulator's endpoint file instead. ``plate``: the plate's name, which labels the
    runs and recordings made through the calibration (default: the emulator's plate, or
    ``calibrated``)."""

    roi: list[int] = field(default_factory=list)
    outset_px: list[float] = field(default_factory=list)
    # [[col,row], ...]; Any: OmegaConf refuses ints in a nested list[list[float]]
    targets_px: list[Any] = field(default_factory=list)
    plate_width_mm: float = 150.0
    endpoint: str = ""
    plate: str = ""


@dataclass
class RobotCalibrateCommand(Config):
    """``vasctk robot calibrate``: camera calibration from a reference frame, into ``out``
    (default: the run directory's ``calibration/``)."""

    calibrate: CalibrateConfig = field(default_factory=CalibrateConfig)
    out: str = ""


@dataclass
class RobotCheckCommand(Config):
    """``vasctk robot check``: connect, report firmware and telemetry, bounded motion."""


@dataclass
class ReportCommand:
    """``vasctk report PATH... [out=DIR] [note=TEXT] [archive=true]``: the bare paths are
    ``paths``; ``out`` defaults to ``<first path>/report``. ``vasctk report docs/results
    summary=true`` rebuilds the current results table (``readme`` and
    ``docs/results/index.md``) from the archived studies instead."""

    paths: list[str] = field(default_factory=list)
    out: str = ""
    note: str = ""  # printed at the top of the report (e.g. the budget it ran at)
    archive: bool = False  # copy the runs' small files next to the report
    summary: bool = False
    readme: str = "README.md"  # the README whose results table summary=true rewrites


@choices
@dataclass
class ExportCommand:
    """``vasctk export run=<run dir> format=torchscript|onnx|run [checkpoint=best] [out=PATH]``
    (``run``: a run directory of the policy alone, to share)."""

    run: str = ""
    format: Literal["torchscript", "onnx", "run"] = "torchscript"
    checkpoint: str = "best"  # best | last | step_<N>
    out: str = ""  # default: <run>/export/actor_<checkpoint>.<pt|onnx>


@dataclass
class RecordInspectCommand:
    """``vasctk record info PATH`` (a summary), ``vasctk record check PATH`` (a
    validation) and ``vasctk record repair PATH`` (the index rebuilt from the episodes that
    verify): the bare path is ``path``."""

    path: str = ""


def experiment_of(c: Config) -> Config:
    """The experiment in a command's node, its arguments left out: what a run saves."""
    return Config(**{f.name: copy.deepcopy(getattr(c, f.name)) for f in fields(Config)})


def own_keys(schema: type) -> set[str]:
    """The keys a command schema adds to the experiment's [`Config`][vasctk.config.schema.Config]
    (all of them for a command that composes no experiment)."""
    experiment = {f.name for f in fields(Config)} if issubclass(schema, Config) else set()
    return {f.name for f in fields(schema)} - experiment
