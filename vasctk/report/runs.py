"""Find the runs under the given paths, read their metrics, and list what is missing.

A run directory is one with ``.hydra/overrides.yaml`` and the ``config.yaml`` that
`vasctk train` writes at start.
A multirun directory has ``multirun.yaml``; its sweep (``key=a,b`` overrides) says which
jobs should exist, so jobs that never started, crashed before writing metrics, or are
still short of their step budget are reported, not silently dropped.
"""

from __future__ import annotations

import itertools
import logging
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
import yaml

log = logging.getLogger(__name__)

GROUP_KEYS = ["algo", "aux_loss", "reward", "phantom", "obs"]
# the learners by name, in the reports' legends and the results table
ALGORITHMS = {"dsac_ae": "DSAC-AE", "sac_discrete": "SAC-Discrete", "sac": "SAC (continuous)"}


@dataclass
class Run:
    path: Path
    overrides: list[str]
    metrics: pd.DataFrame | None
    status: str  # complete | partial | no metrics
    tags: dict = field(default_factory=dict)
    total_steps: int | None = None
    # overrides (other than the seed) whose values differ between the runs of one report,
    # e.g. algo.precision=fp32,bf16: each value its own group, not averaged together
    swept: dict = field(default_factory=dict)

    @property
    def group(self) -> str:
        parts = [f"{k}={self.tags.get(k, '?')}" for k in GROUP_KEYS]
        return " / ".join(parts + [f"{k}={v}" for k, v in sorted(self.swept.items())])

    @property
    def last_step(self) -> int:
        if self.metrics is None or self.metrics.empty:
            return 0
        return int(self.metrics.step.max())


@dataclass
class Missing:
    where: Path
    overrides: list[str]
    reason: str


def _split_top_level(value: str) -> list[str]:
    """``a,b`` → [a, b], leaving commas inside brackets or quotes alone."""
    parts, depth, cur, quote = [], 0, "", None
    for ch in value:
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "[({":
            depth += 1
        elif ch in "])}":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(cur)
            cur = ""
            continue
        cur += ch
    parts.append(cur)
    return parts


def expected_jobs(multirun_yaml: Path) -> list[dict[str, str]]:
    """Every job of a basic-sweeper multirun, as ``{key: value}``: the sweep axes of the
    command line (``key=a,b``) and of the config (``hydra.sweeper.params``)."""
    cfg = yaml.safe_load(multirun_yaml.read_text()) or {}
    hydra = cfg.get("hydra", {})
    params = (hydra.get("sweeper") or {}).get("params") or {}
    pairs = [(k, str(v)) for k, v in params.items()]
    # the command line wins over the preset's sweep (`reward=sparse` narrows `full,dense,sparse`)
    pairs += [o.partition("=")[::2] for o in hydra.get("overrides", {}).get("task", []) or []]
    axes = {}
    for key, value in pairs:
        axes[key] = _split_top_level(value)
    keys = list(axes)
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*axes.values())]


def _same_job(expected: dict[str, str], overrides: list[str]) -> bool:
    got = {k: _value(v) for k, _, v in (o.partition("=") for o in overrides)}
    return all(got.get(k) == _value(v) for k, v in expected.items())


def _value(text: str) -> str | float:
    """An override's value as the job saw it: Hydra writes `3e-4` typed on the command line as
    0.0003 and `false` as False in the job's overrides.yaml."""
    try:
        return float(text)
    except ValueError:
        return text.lower()


def _total_steps(run_dir: Path) -> int | None:
    cfg_file = run_dir / ".hydra" / "config.yaml"
    if not cfg_file.is_file():
        return None
    cfg = yaml.safe_load(cfg_file.read_text()) or {}
    return (cfg.get("train") or {}).get("total_steps")


def read_run(run_dir: Path) -> Run:
    overrides = yaml.safe_load((run_dir / ".hydra" / "overrides.yaml").read_text()) or []
    metrics_file = run_dir / "metrics.parquet"
    total = _total_steps(run_dir)
    if not metrics_file.is_file():
        return Run(run_dir, overrides, None, "no metrics", total_steps=total)
    try:
        df = pd.read_parquet(metrics_file)
    except Exception as e:  # a damaged file must not stop the whole report
        log.warning("%s: cannot read (%s)", metrics_file, e)
        return Run(run_dir, overrides, None, "unreadable metrics", total_steps=total)
    tags = {k: df[k].iloc[0] for k in [*GROUP_KEYS, "seed"] if k in df and len(df)}
    run = Run(run_dir, overrides, df, "complete", tags, total)
    if total is not None and run.last_step < total:
        run.status = f"partial ({run.last_step} of {total} steps)"
    return run


def find_runs(paths: list[Path]) -> tuple[list[Run], list[Missing]]:
    runs: list[Run] = []
    missing: list[Missing] = []
    seen: set[Path] = set()
    for root in paths:
        root = Path(root)
        if not root.exists():
            missing.append(Missing(root, [], "path does not exist"))
            continue
        # a training run wrote config.yaml at start (eval and phantom jobs do not)
        run_dirs = sorted(
            p.parent.parent
            for p in root.glob("**/.hydra/overrides.yaml")
            if (p.parent.parent / "config.yaml").is_file()
        )
        for d in run_dirs:
            if d.resolve() in seen:
                continue
            seen.add(d.resolve())
            runs.append(read_run(d))
        for mr in sorted(root.glob("**/multirun.yaml")):
            jobs = [r.overrides for r in runs if mr.parent in r.path.parents]
            for job in expected_jobs(mr):
                if not any(_same_job(job, o) for o in jobs):
                    overrides = [f"{k}={v}" for k, v in job.items()]
                    missing.append(Missing(mr.parent, overrides, "job directory missing"))
        if not run_dirs and not list(root.glob("**/multirun.yaml")):
            missing.append(Missing(root, [], "no vasctk run under this path"))
    _mark_swept(runs)
    return runs, missing


# keys that set how a run computes, logs or is kept, not what it learns: runs that differ
# only in them are one condition
NOT_A_CONDITION = (
    "seed", "train.progress", "resume", "device", "train.learner_threads", "train.host_memory",
    "train.log_every", "train.checkpoint_every", "train.keep_buffer", "train.resume_buffer",
    "train.tensorboard", "train.logger", "train.ray_address",
)  # fmt: skip


def _mark_swept(runs: list[Run]) -> None:
    """Set each run's ``swept``: the override keys whose values differ between runs that
    the tags (algorithm, loss, reward, phantom, observation) would put in one group."""
    given = [{k: str(v) for k, _, v in (o.partition("=") for o in r.overrides)} for r in runs]
    by_tags: dict[str, list[dict]] = {}
    for run, g in zip(runs, given, strict=True):
        by_tags.setdefault(str([run.tags.get(k) for k in GROUP_KEYS]), []).append(g)
    keys = {k for g in given for k in g if k not in NOT_A_CONDITION and not k.startswith("hydra")}
    varying = sorted(
        k for k in keys if any(len({g.get(k) for g in same}) > 1 for same in by_tags.values())
    )
    for run, g in zip(runs, given, strict=True):
        run.swept = {k: g[k] for k in varying if k in g}  # a run that left it: its default
