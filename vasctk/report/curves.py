"""Learning curves across seeds: each run's curve, the groups' means with their 95 % CI bands
over seeds, the groups' labels and the plots."""

from __future__ import annotations

import logging
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from .runs import ALGORITHMS, Run
from .stats import (
    across_seeds,
)

log = logging.getLogger(__name__)


WINDOW = 10  # the paper's "mean reward of the last 10 trajectories"
EVAL_SHOWN = ["success", "progress", "steps", "reward_per_step", "safety_violations"]


def _metrics(run: Run) -> pd.DataFrame:
    """The run's metrics (a run listed without them has none to draw)."""
    return run.metrics if run.metrics is not None else pd.DataFrame(columns=["phase", "metric"])


def episode_curve(run: Run, metric: str) -> pd.Series:
    """Rolling mean over the last 10 episodes of an episode metric, indexed by env step."""
    m = _metrics(run)
    ep = m[(m.phase == "episode") & (m.metric == metric)]
    if ep.empty:
        return pd.Series(dtype=float)
    s = ep.set_index("step").value.sort_index()
    return s.rolling(WINDOW, min_periods=1).mean()


def train_curve(run: Run, metric: str) -> pd.Series:
    m = _metrics(run)
    tr = m[(m.phase == "train") & (m.metric == metric)]
    return tr.set_index("step").value.sort_index()


def eval_curve(run: Run, metric: str) -> pd.Series:
    """An evaluation metric at each periodic evaluation during training, by env step."""
    m = _metrics(run)
    ev = m[(m.phase == "eval") & (m.metric == metric)]
    return ev.set_index("step").value.sort_index()


def _curve_rows(group: str, metric: str, steps, values: np.ndarray) -> list[dict]:
    """One row per step of a group's curve: the mean over its seeds (``values``: seeds ×
    steps) with the standard deviation and the mean's 95 % CI."""
    agg = across_seeds(values)
    return [{"group": group, "metric": metric, "step": x, **{k: v[i] for k, v in agg.items()},
             "seeds": len(values)} for i, x in enumerate(steps)]  # fmt: skip


def group_eval_curves(runs: list[Run], metric: str) -> pd.DataFrame:
    """The mean across seeds with its 95 % CI at the evaluation steps every seed of a group
    has (no interpolation: the points are the evaluations)."""
    by_group: dict[str, list[pd.Series]] = {}
    for r in runs:
        if r.metrics is not None and len(s := eval_curve(r, metric)):
            by_group.setdefault(r.group, []).append(s[~s.index.duplicated(keep="last")])
    rows = []
    for group, series in by_group.items():
        steps = sorted(set.intersection(*(set(s.index) for s in series)))
        if not steps:
            continue
        values = np.array([[s[x] for x in steps] for s in series], dtype=float)
        rows += _curve_rows(group, f"eval_{metric}", steps, values)
    return pd.DataFrame(rows)


def group_curves(runs: list[Run], curve, metric: str, points: int = 50) -> pd.DataFrame:
    """The mean across the runs (seeds) of each group with its 95 % CI, on a common step
    grid."""
    rows = []
    by_group: dict[str, list[pd.Series]] = {}
    for r in runs:
        if r.metrics is None:
            continue
        s = curve(r, metric)
        if len(s):
            by_group.setdefault(r.group, []).append(s)
    for group, series in by_group.items():
        hi = min(s.index.max() for s in series)  # only where every seed has data
        lo = max(s.index.min() for s in series)
        grid = np.linspace(lo, hi, points) if hi > lo else np.array([hi])
        values = np.stack([np.interp(grid, s.index.values, s.values) for s in series])
        rows += _curve_rows(group, metric, grid, values)
    return pd.DataFrame(rows)


AUX_LOSSES = {"focal": "focal", "ce": "cross-entropy"}


def group_labels(runs: list[Run]) -> dict[str, str]:
    """A legend label per group: the algorithm by name ("DSAC-AE (focal)"), then whichever
    of reward, phantom and observation differ between the groups of this report."""
    groups = {r.group: r.tags for r in runs}
    varying = [
        k for k in ("reward", "phantom", "obs") if len({str(t.get(k)) for t in groups.values()}) > 1
    ]
    labels = {}
    for group, tags in groups.items():
        algo = str(tags.get("algo", "?"))
        label = ALGORITHMS.get(algo, algo)
        if algo == "dsac_ae":
            aux = str(tags.get("aux_loss", "?"))
            label += f" ({AUX_LOSSES.get(aux, aux)})"
        labels[group] = ", ".join([label, *(f"{k}={tags.get(k)}" for k in varying)])
    swept = {r.group: r.swept for r in runs}  # the settings that set a group apart
    for group, settings in swept.items():
        labels[group] = ", ".join([labels[group], *(f"{k}={v}" for k, v in settings.items())])
    return labels


def plot_curves(
    curves: pd.DataFrame,
    ylabel: str,
    title: str,
    out: Path,
    markers: bool = False,
    limits: tuple[float, float] | None = None,
    labels: dict[str, str] | None = None,
) -> Path | None:
    """The mean over seeds per group, its 95 % confidence interval shaded (groups of one
    seed: the line alone); ``limits`` clips the band (a rate stays in [0, 1]). Written as
    PNG and, beside it, PDF (vector, for a paper)."""
    if curves.empty:
        return None
    labels = labels or {}
    with plt.style.context("seaborn-v0_8-colorblind"):
        fig, ax = plt.subplots(figsize=(6.4, 3.8))
        lo, hi = limits if limits is not None else (-np.inf, np.inf)
        for group, g in curves.groupby("group"):
            n = int(g.seeds.iloc[0])
            seeds = f"{n} seeds" if n > 1 else "1 seed"
            ax.plot(
                g.step, g["mean"], marker="o" if markers else None, markersize=4,
                label=f"{labels.get(group, group)} ({seeds})",
            )  # fmt: skip
            if n > 1:
                ax.fill_between(g.step, g["low"].clip(lo, hi), g["high"].clip(lo, hi), alpha=0.2)
        if limits is not None:
            ax.set_ylim(limits[0] - 0.03, limits[1] + 0.03)
        ax.set_xlabel("environment steps")
        ax.set_ylabel(ylabel)
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(out, dpi=130)
        fig.savefig(out.with_suffix(".pdf"))
        plt.close(fig)
    return out
