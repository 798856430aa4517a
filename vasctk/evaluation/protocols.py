"""Evaluation protocols: which phantoms, targets and seeds; checkpoint selection; summaries.

An evaluation writes, under its output directory: ``episodes.parquet`` and ``episodes.csv``
(one row per episode, tagged with split, phantom, target and checkpoint), ``summary.csv``
(mean, std and count of each metric per split) and ``summary.md`` (the thesis's Table 4.1
layout). With checkpoint selection, ``selection.csv`` holds each checkpoint's val score.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd
from tqdm import tqdm

from .. import phantoms
from ..env.backends import episodes_held
from ..env.make import make_env
from .episodes import METRICS, run_episode
from .interval import rate_with_interval
from .policies import Policy
from .video import EpisodeVideo

if TYPE_CHECKING:
    from ..config.schema import Config

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Case:
    """One group of episodes: a phantom and target of a split, and their seeds."""

    split: str
    phantom: str
    target: int
    seeds: tuple[int, ...]


def cases(cfg: Config, splits: list[str] | None = None) -> list[Case]:
    ev = cfg.eval
    if ev.name == "paper":
        seeds = tuple(ev.seed + i for i in range(_replayable(cfg, ev.episodes)))
        return [Case("paper", cfg.phantom.name, cfg.phantom.target, seeds)]
    out = []
    for split in splits or ev.splits:
        for name in phantoms.anatomy_set(split_set(ev.anatomies, split)):
            tree = phantoms.load(dataclasses.replace(cfg.phantom, name=name, target=0))
            for target in range(min(ev.targets_per_anatomy, len(tree.targets))):
                base = ev.seed + 1000 * target
                seeds = tuple(base + i for i in range(ev.episodes))
                out.append(Case(split, name, target, seeds))
    return out


def split_set(anatomies: str, split: str) -> str:
    """The anatomy set a split of ``eval.anatomies`` (thesis or mixed, checked when
    the config is built) draws from."""
    return split if anatomies == "thesis" else f"{anatomies}_{split}"


def _replayable(cfg: Config, episodes: int) -> int:
    """On ``backend=replay``, no more episodes than the recording holds: the replay would
    serve the same ones again, and count repeats as new evidence."""
    held = episodes_held(cfg.backend)
    if held is None:
        return episodes
    if episodes > held:
        log.warning(
            "backend=replay: %s holds %d episodes that verify, so eval.episodes=%d evaluates "
            "those %d (each once)", cfg.backend.path, held, episodes, held,
        )  # fmt: skip
        return max(held, 1)
    return episodes


def _case_config(cfg: Config, case: Case) -> Config:
    phantom = dataclasses.replace(cfg.phantom, name=case.phantom, target=case.target)
    env = cfg.env
    if cfg.eval.max_steps > 0:
        env = dataclasses.replace(env, max_steps=cfg.eval.max_steps)
    return dataclasses.replace(cfg, phantom=phantom, env=env)


def run_cases(
    cfg,
    policy: Policy,
    case_list: list[Case],
    label: str = "",
    progress: bool = True,
    video_dir: Path | None = None,
) -> pd.DataFrame:
    """Every episode of every case, one row each. With ``video_dir``, the first
    ``eval.video_episodes`` episodes (0: all) are also written there as videos, named by
    case, seed and outcome."""
    rows = []
    total = sum(len(c.seeds) for c in case_list)
    videos_left = 0
    if video_dir is not None:
        videos_left = cfg.eval.video_episodes or total
    with tqdm(total=total, desc=f"eval {label}".strip(), unit="ep", disable=not progress) as bar:
        for case in case_list:
            env = make_env(_case_config(cfg, case))
            try:
                for seed in case.seeds:
                    video = EpisodeVideo(env) if videos_left > 0 else None
                    rec = run_episode(env, policy, seed, video)
                    if video is not None and video_dir is not None:
                        outcome = "success" if rec.success else "fail"
                        name = f"{case.split}_{case.phantom}_t{case.target}_seed{seed}_{outcome}"
                        video.write(video_dir / f"{name}.{cfg.eval.video_format}")
                        videos_left -= 1
                    rows.append(
                        {
                            "split": case.split,
                            "phantom": case.phantom,
                            "target": case.target,
                            **dataclasses.asdict(rec),
                        }
                    )
                    bar.update(1)
            finally:
                env.close()
    return pd.DataFrame(rows)


def summarize_by_split(episodes: pd.DataFrame) -> pd.DataFrame:
    """Long table: split, metric, mean, std, n (success as a rate)."""
    rows = []
    for split, g in episodes.groupby("split", sort=False):
        for m in (m for m in METRICS if m in g):
            v = g[m].astype(float)
            rows.append(
                {
                    "split": split,
                    "metric": m,
                    "mean": v.mean(),
                    "std": v.std(ddof=0),
                    "n": len(v),
                }
            )
    return pd.DataFrame(rows)


def summary_markdown(summary: pd.DataFrame, title: str) -> str:
    """Success, progress, steps and reward per step per split (thesis Tables 4.1/4.2)."""
    wide = summary.pivot(index="split", columns="metric", values=["mean", "std"])
    lines = [
        f"# {title}",
        "",
        "Success with its Wilson 95 % interval over the episodes; the other columns mean ± std.",
        "",
        "| split | episodes | success [95 % CI] | progress | steps | reward / step "
        "| safety violations |",
        "|---|---|---|---|---|---|---|",
    ]
    n = summary.groupby("split", sort=False)["n"].first()
    for split in n.index:

        def cell(m: str, fmt: str = "{:.2f}", s: str = split) -> str:
            return (fmt + " ± " + fmt).format(wide.loc[s, ("mean", m)], wide.loc[s, ("std", m)])

        successes = round(wide.loc[split, ("mean", "success")] * n[split])
        lines.append(
            f"| {split} | {n[split]} | {rate_with_interval(successes, n[split])} "
            f"| {cell('progress')} | {cell('steps', '{:.0f}')} | {cell('reward_per_step')} "
            f"| {cell('safety_violations', '{:.1f}')} |"
        )
    return "\n".join(lines) + "\n"


def score(episodes: pd.DataFrame) -> tuple[float, float]:
    """Checkpoint selection key: success rate, then mean progress."""
    return float(episodes["success"].mean()), float(episodes["progress"].mean())


def select_checkpoint(
    cfg, checkpoints: list[str], policy_for: Callable[[str], Policy], progress: bool = True
) -> tuple[str, pd.DataFrame]:
    """Score every checkpoint on the val split; the best by success, then progress."""
    val = cases(cfg, ["val"])
    rows = []
    for name in checkpoints:
        eps = run_cases(cfg, policy_for(name), val, label=f"val {name}", progress=progress)
        s, p = score(eps)
        rows.append({"checkpoint": name, "val_success": s, "val_progress": p})
        log.info("checkpoint %s on val: success %.0f%%, progress %.2f", name, 100 * s, p)
    table = pd.DataFrame(rows)
    best = table.sort_values(["val_success", "val_progress"], ascending=False, kind="stable")
    return str(best.iloc[0]["checkpoint"]), table


def write_outputs(out_dir: Path, episodes: pd.DataFrame, title: str) -> pd.DataFrame:
    out_dir.mkdir(parents=True, exist_ok=True)
    episodes.to_parquet(out_dir / "episodes.parquet", index=False)
    episodes.to_csv(out_dir / "episodes.csv", index=False)
    summary = summarize_by_split(episodes)
    summary.to_csv(out_dir / "summary.csv", index=False)
    (out_dir / "summary.md").write_text(summary_markdown(summary, title))
    return summary
