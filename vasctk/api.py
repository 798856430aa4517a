"""vasctk from Python: the commands of the CLI as functions, for notebooks and scripts.

    from vasctk import api

    run = api.train(["experiment=smoke_train", "train.mode=sync"], "outputs/py/run")
    summary = api.evaluate(run, ["eval.episodes=5"])
    api.report([run], "outputs/py/report")

Each takes the same ``key=value`` overrides as the command line and writes the same files, so
a run made here is evaluated, reported and resumed by ``vasctk`` like any other.
"""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd

os.environ.setdefault("RL_LOGGING_LEVEL", "WARNING")  # as the CLI: TorchRL's INFO lines off

from .config.compose import compose
from .config.schema import Config

__all__ = ["compose", "evaluate", "evaluate_policy", "make_env", "report", "train"]


def make_env(overrides: list[str] | None = None):
    """The environment ``vasctk`` would build from these overrides (numpy in, numpy out;
    ``env.reward.terms`` are the reward terms, ``env.backend`` the simulator or robot)."""
    from .env.make import make_env as _make_env

    return _make_env(compose(overrides))


def train(overrides: list[str], run_dir: str | Path) -> Path:
    """``vasctk train <overrides>`` into ``run_dir`` (which must not hold another run);
    returns the run directory."""
    from .runs.artifacts import write_run_record
    from .train.trainer import Trainer

    run_dir = Path(run_dir)
    cfg: Config = compose(list(overrides))
    trainer = Trainer(cfg, run_dir)  # refuses a directory that holds another run
    # what the CLI writes, and in .hydra/ what Hydra would (the report finds runs by it)
    for folder in (run_dir, run_dir / ".hydra"):
        folder.mkdir(parents=True, exist_ok=True)
        write_run_record(folder, cfg, list(overrides))
    trainer.run()
    return run_dir


def evaluate(run: str | Path, overrides: list[str] | None = None) -> pd.DataFrame:
    """``vasctk eval run=<run> <overrides>``: one row per episode (also written, with its
    summary, under ``<run>/eval/<protocol>-<checkpoint>[-<overrides>]/``)."""
    from .evaluation.command import evaluate_run

    return evaluate_run(str(run), list(overrides or []), progress=False)


def evaluate_policy(policy: str, overrides: list[str], out_dir: str | Path) -> pd.DataFrame:
    """``vasctk eval policy=<expert|forward|random|...> <overrides>`` into ``out_dir``."""
    from .evaluation.command import evaluate_scripted

    return evaluate_scripted(compose(list(overrides)), policy, Path(out_dir), progress=False)


def report(paths: list[str | Path], out: str | Path, note: str = "") -> Path:
    """``vasctk report <paths> out=<out>``; returns the path of ``report.md``."""
    from .report import build_report

    return build_report([Path(p) for p in paths], Path(out), note=note)
