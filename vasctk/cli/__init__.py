"""`vasctk <command> [key=value ...]`: one entry point, a table of commands
([`COMMANDS`][vasctk.cli.COMMANDS]), each with its own config node
([`vasctk.config.commands`][vasctk.config.commands]).

The commands that run an experiment go through Hydra's application entry with a primary
config of their own ([`vasctk.cli.entry`][vasctk.cli.entry]); the commands that read results
read their few keys with a small parser of their own."""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from . import actions as A
from .entry import read_arguments, run_experiment_command


@dataclass(frozen=True)
class Command:
    """One command: its words, what it runs, the schema of its config node and its help.

    ``run_dir``: it runs an experiment in a Hydra run directory (logs, ``.hydra/``, sweeps
    with ``-m``); otherwise it reads results and reads its node from its arguments alone.
    ``one_job``: an experiment preset's seed sweep does not apply (it would repeat the same
    episodes). ``positional``: the key that words without ``=`` fill (report's paths).
    ``needs``: the key that must be given, and what to give (the commands that read
    results). ``writes_elsewhere``: its results go to a place of their own, so no run
    directory is made just for its log: always (True), or when this key is given (``out``,
    ``run``). ``continues``: the key naming a run this command goes on with, in whose
    directory it runs (train's ``resume``)."""

    words: tuple[str, ...]
    run: Callable[[Any], int | None]
    schema: type
    help: str
    run_dir: bool = True
    one_job: bool = False
    positional: str | None = None
    needs: tuple[str, str] | None = None
    writes_elsewhere: bool | str = False
    continues: str | None = None

    @property
    def name(self) -> str:
        return " ".join(self.words)

    @property
    def key(self) -> str:
        """The name of the command's primary config (``vasctk_<key>``)."""
        return "_".join(self.words)

    def usage(self) -> str:
        """The schema docstring's first ``vasctk ...`` span, else the command's name."""
        spans = (self.schema.__doc__ or "").split("``")[1::2]
        shown = next((s for s in spans if s.startswith(f"vasctk {self.name}")), None)
        return f"usage: {shown or 'vasctk ' + self.name + ' [key=value ...]'}"


C = A.C
COMMANDS: list[Command] = [
    Command(("phantom", "show"), A.phantom_show, C.PhantomShowCommand,
            "draw a phantom with its correct path (PNG) [out=FILE]", writes_elsewhere="out"),
    Command(("phantom", "list"), A.phantom_list, C.PhantomListCommand, "list the phantoms",
            writes_elsewhere=True),
    Command(("rollout",), A.rollout, C.RolloutCommand,
            "run the env with a scripted policy=random|forward|... episodes=N (PNG + CSV)"),
    Command(("train",), A.train, C.TrainCommand,
            "train an agent (DSAC-AE, SAC-Discrete, SAC); resume=<run dir> continues",
            continues="resume"),
    Command(("eval",), A.eval, C.EvalCommand,
            "evaluate run=<dir> or a scripted policy=expert|forward|... (eval=paper|split)",
            one_job=True, writes_elsewhere="run"),
    Command(("report",), A.report, C.ReportCommand,
            "report on run / multirun dirs [out=DIR] [note=TEXT] [archive=true]",
            run_dir=False, positional="paths",
            needs=("paths", "the run or multirun directories to report on")),
    Command(("export",), A.export, C.ExportCommand,
            "run=<dir> format=torchscript|onnx [checkpoint=best] [out=FILE]", run_dir=False,
            needs=("run", "run=<run dir>")),
    Command(("record",), A.record, C.RecordCommand,
            "record episodes: policy=random|...|checkpoint:<run> episodes=N out=DIR",
            one_job=True, writes_elsewhere=True),
    Command(("record", "info"), A.record_info, C.RecordInspectCommand,
            "summarise a recording folder", run_dir=False, positional="path",
            needs=("path", "the recording folder")),
    Command(("record", "check"), A.record_check, C.RecordInspectCommand,
            "validate a recording folder", run_dir=False, positional="path",
            needs=("path", "the recording folder")),
    Command(("record", "repair"), A.record_repair, C.RecordInspectCommand,
            "rebuild a recording's index from the episodes that verify", run_dir=False,
            positional="path", needs=("path", "the recording folder")),
    Command(("robot", "emulate"), A.robot_emulate, C.RobotEmulateCommand,
            "a robot emulator on a pseudo-terminal, with a camera stream",
            writes_elsewhere=True),
    Command(("robot", "calibrate"), A.robot_calibrate, C.RobotCalibrateCommand,
            "camera calibration from a reference frame (+ overlay PNG)",
            writes_elsewhere="out"),
    Command(("robot", "check"), A.robot_check, C.RobotCheckCommand,
            "connect, report firmware and telemetry, bounded motion test",
            writes_elsewhere=True),
]  # fmt: skip
"""Every command: its words, what it runs, its node, its help and how it uses Hydra."""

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
    """``vasctk`` (the console script): the command the first words name, given the rest."""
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
    if cmd.run_dir:
        return run_experiment_command(cmd, rest)
    node = read_arguments(cmd, rest)
    if isinstance(node, int):  # the arguments' problem, said; or --help
        return node
    return int(cmd.run(node) or 0)
