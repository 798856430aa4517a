"""Aggregate statistics of held-out success across seeds, as RL papers now report them
(Agarwal et al., "Deep RL at the edge of the statistical precipice", NeurIPS 2021): the mean
and the interquartile mean (IQM) of the seeds' success rates with 95 % stratified bootstrap
confidence intervals, the probability of improvement between two groups, and performance
profiles.

The resampling is scipy's (``scipy.stats.bootstrap``). The stratified bootstrap keeps
each seed as a stratum and resamples the episodes within it; the seeds' rates, averaged (or
their IQM), are the statistic. The probability of improvement P(X > Y) is the Mann-Whitney
U of the two groups' seed rates over the number of pairs, bootstrapped over the seeds.
"""

from __future__ import annotations

import itertools
import re
import textwrap
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

CONFIDENCE = 0.95
RESAMPLES = 2000


@dataclass(frozen=True)
class Estimate:
    """A statistic with its confidence interval and what it rests on."""

    value: float
    low: float
    high: float
    seeds: int
    episodes: int


def iqm(rates: np.ndarray, axis: int = -1) -> np.ndarray:
    """Interquartile mean: the mean of the middle 50 % (scipy's 25 % trimmed mean)."""
    return stats.trim_mean(rates, 0.25, axis=axis)


def _seed_statistic(aggregate: Callable) -> Callable:
    """A statistic of per-seed episode samples: each seed's success rate, then
    ``aggregate`` (mean or IQM) over the seeds; vectorised over scipy's resamples."""

    def statistic(*per_seed: np.ndarray, axis: int = -1) -> np.ndarray:
        rates = np.stack([np.mean(s, axis=axis) for s in per_seed], axis=-1)
        return aggregate(rates, axis=-1)

    return statistic


def _interval(data: tuple, statistic: Callable, seed: int) -> tuple:
    """The statistic and its 95 % percentile-bootstrap interval, resampling within each of
    ``data``'s samples; a sample of one value cannot be resampled, so no interval (NaN)."""
    point = float(statistic(*data))
    if any(len(d) < 2 for d in data):
        return point, float("nan"), float("nan")
    if all(np.ptp(d) == 0 for d in data):  # nothing varies: no resample can differ
        return point, point, point
    res = stats.bootstrap(
        data, statistic, n_resamples=RESAMPLES, confidence_level=CONFIDENCE,
        method="percentile", vectorized=True, rng=np.random.default_rng(seed),
    )  # fmt: skip
    ci = res.confidence_interval
    return point, float(ci.low), float(ci.high)


def success_estimates(per_seed: list[np.ndarray], seed: int = 0) -> dict[str, Estimate]:
    """Mean and IQM of the seeds' success rates, each with its 95 % stratified bootstrap CI
    (episodes resampled within each seed). ``per_seed``: one array of episode outcomes (0/1)
    per seed."""
    data = tuple(np.asarray(s, dtype=float) for s in per_seed)
    n_eps = sum(len(s) for s in data)
    out = {}
    for name, agg in (("mean", np.mean), ("iqm", iqm)):
        if len(data) == 1 and name == "iqm":
            agg = np.mean  # one seed: the IQM of one rate is that rate
        value, low, high = _interval(data, _seed_statistic(agg), seed)
        out[name] = Estimate(value, low, high, len(data), n_eps)
    return out


def probability_of_improvement(x_rates: np.ndarray, y_rates: np.ndarray, seed: int = 0) -> Estimate:
    """P(X > Y): the chance that a seed of X scores above a seed of Y (ties count half),
    with its 95 % bootstrap CI over the seeds of both."""

    def statistic(x: np.ndarray, y: np.ndarray, axis: int = -1) -> np.ndarray:
        x, y = np.moveaxis(x, axis, -1), np.moveaxis(y, axis, -1)
        gt = (x[..., :, None] > y[..., None, :]).mean(axis=(-2, -1))
        eq = (x[..., :, None] == y[..., None, :]).mean(axis=(-2, -1))
        return gt + 0.5 * eq

    x, y = np.asarray(x_rates, float), np.asarray(y_rates, float)
    value, low, high = _interval((x, y), statistic, seed)
    return Estimate(value, low, high, len(x) + len(y), 0)


def across_seeds(values: np.ndarray) -> dict[str, np.ndarray]:
    """Per column of ``values`` (seeds × points): the mean, the sample standard deviation
    and the mean's 95 % confidence interval (Student's t with n − 1 degrees of freedom: few
    seeds widen it, as they should); one seed gives a point, not an interval."""
    n = values.shape[0]
    mean = values.mean(0)
    if n < 2:
        return {"mean": mean, "std": np.zeros_like(mean), "low": mean, "high": mean}
    std = values.std(0, ddof=1)
    half = stats.t.ppf(0.975, n - 1) * std / np.sqrt(n)
    return {"mean": mean, "std": std, "low": mean - half, "high": mean + half}


def evaluation_label(folder: Path) -> str:
    """An evaluation's folder name; one whose checkpoint was selected on val
    (``selection.csv``) is named by that, not by the step each seed's selection chose, so
    the seeds of one study pool."""
    if (folder / "selection.csv").is_file():
        return re.sub(r"^([a-z]+)-step_\d+", r"\1-selected_on_val", folder.name)
    return folder.name


def held_out_episodes(runs: list) -> pd.DataFrame:
    """Every `vasctk eval` episode of these runs: group, evaluation, split, run, success."""
    frames = []
    for r in runs:
        for f in sorted(Path(r.path, "eval").glob("*/episodes.csv")):
            ep = pd.read_csv(f, usecols=lambda c: c in ("success", "split"))
            # the folder names the protocol, checkpoint and episode seeds: alike across a
            # group's seeds, so the seeds of one evaluation are pooled
            ep["group"], ep["evaluation"], ep["run"] = (
                r.group,
                evaluation_label(f.parent),
                str(r.path),
            )
            frames.append(ep)
    if not frames:
        return pd.DataFrame(columns=["group", "evaluation", "split", "run", "success"])
    return pd.concat(frames, ignore_index=True)


def outcomes_from_rates(table: pd.DataFrame, evaluation: str) -> pd.DataFrame:
    """The episodes of an evaluation table that kept only each run's success rate and its
    number of episodes (``group``, ``seed``, ``split``, ``success``, ``episodes``): a success
    is 0 or 1, so a rate over n episodes is exactly round(rate × n) successes, and the
    bootstrap over episodes within a seed needs nothing more. ``evaluation`` names the
    protocol the rows share."""
    frames = []
    for row in table.itertuples(index=False):
        n = int(row.episodes)
        k = round(float(row.success) * n)
        if not 0 <= k <= n or abs(k - float(row.success) * n) > 1e-6:
            raise ValueError(
                f"group {row.group} seed {row.seed}: success {row.success} is not a count "
                f"of {n} episodes"
            )
        frames.append(pd.DataFrame({
            "success": [1.0] * k + [0.0] * (n - k), "split": row.split, "group": row.group,
            "evaluation": evaluation, "run": f"{row.group} seed {row.seed}",
        }))  # fmt: skip
    return pd.concat(frames, ignore_index=True)


def summary_table(episodes: pd.DataFrame) -> pd.DataFrame:
    """Per (group, evaluation, split): seeds, episodes, mean and IQM of held-out success
    with their 95 % CIs."""
    rows = []
    for (group, evaluation, split), g in episodes.groupby(["group", "evaluation", "split"]):
        per_seed = [s.success.to_numpy(float) for _, s in g.groupby("run")]
        est = success_estimates(per_seed)
        mean, iqm_ = est["mean"], est["iqm"]
        rows.append({
            "group": group, "evaluation": evaluation, "split": split,
            "seeds": mean.seeds, "episodes": mean.episodes,
            "mean": mean.value, "mean_low": mean.low, "mean_high": mean.high,
            "iqm": iqm_.value, "iqm_low": iqm_.low, "iqm_high": iqm_.high,
        })  # fmt: skip
    return pd.DataFrame(rows)


def seed_rates(episodes: pd.DataFrame) -> pd.DataFrame:
    """Each run's held-out success rate per (group, evaluation, split)."""
    keys = ["group", "evaluation", "split", "run"]
    return episodes.groupby(keys).success.mean().rename("rate").reset_index()


def improvement_table(episodes: pd.DataFrame) -> pd.DataFrame:
    """P(X > Y) for every ordered pair of groups evaluated alike (same evaluation, split)."""
    rates = seed_rates(episodes)
    rows = []
    for (evaluation, split), same in rates.groupby(["evaluation", "split"]):
        by_group = {g: r.rate.to_numpy() for g, r in same.groupby("group")}
        for x, y in itertools.permutations(sorted(by_group), 2):
            p = probability_of_improvement(by_group[x], by_group[y])
            rows.append({
                "X": x, "Y": y, "evaluation": evaluation, "split": split,
                "seeds_x": len(by_group[x]), "seeds_y": len(by_group[y]),
                "p": p.value, "p_low": p.low, "p_high": p.high,
            })  # fmt: skip
    return pd.DataFrame(rows)


def plot_performance_profiles(episodes: pd.DataFrame, out: Path, labels: dict) -> Path | None:
    """Performance profiles: for each threshold τ, the fraction of a group's seeds whose
    held-out success is at least τ (one panel per evaluation and split)."""
    import matplotlib.pyplot as plt

    rates = seed_rates(episodes)
    if rates.empty:
        return None
    panels = list(rates.groupby(["evaluation", "split"]))
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 3.8), squeeze=False)
    taus = np.linspace(0.0, 1.0, 101)
    for ax, ((evaluation, split), same) in zip(axes[0], panels, strict=True):
        for group, g in same.groupby("group"):
            r = g.rate.to_numpy()
            ax.step(taus, [(r >= t).mean() for t in taus], where="post",
                    label=f"{labels.get(group, group)} ({len(r)} seeds)")  # fmt: skip
        ax.set_xlabel("held-out success τ")
        ax.set_ylabel("fraction of seeds with success ≥ τ")
        ax.set_title(textwrap.fill(f"{evaluation} ({split})", 48), fontsize=8)
        ax.set_ylim(-0.02, 1.02)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=130)
    plt.close(fig)
    return out
