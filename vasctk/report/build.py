"""`vasctk report`: learning curves, evaluation tables, reconstruction loss, images, timing.

Writes into the output directory: ``report.md``, a self-contained ``report.html`` (PNG plots
embedded), the PNGs, and CSV tables: ``runs.csv`` (one row per run: status, steps, wall time,
steps/s), ``curves.csv`` (the plotted means, standard deviations and 95 % CIs over
seeds), ``eval.csv`` (every evaluation summary found), ``held_out_stats.csv`` (per group
and evaluation: the mean and IQM of the seeds' held-out success with 95 % stratified
bootstrap CIs, ``vasctk.report.stats``),
``improvement.csv`` (the probability of improvement between groups evaluated alike),
``performance_profile.png`` and ``missing.csv``. With ``archive=true`` it also copies each
run's tidy data (configs, metrics, evaluation summaries and episodes; no buffers or
checkpoints) into ``runs/``, so that the
report can be rebuilt, or a later study compared with these runs, after the run
directories are gone: ``vasctk report <out>/runs <new runs>``.
"""

from __future__ import annotations

import logging
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from .archive import archive_runs
from .curves import (
    EVAL_SHOWN,
    episode_curve,
    group_curves,
    group_eval_curves,
    group_labels,
    plot_curves,
    train_curve,
)
from .markdown import _ci, _markdown_to_html, _md_table, held_out_markdown, improvement_markdown
from .runs import Run, find_runs
from .stats import (
    evaluation_label,
    held_out_episodes,
    improvement_table,
    plot_performance_profiles,
    summary_table,
)

log = logging.getLogger(__name__)


def run_table(runs: list[Run]) -> pd.DataFrame:
    rows = []
    for r in runs:
        row = {"run": str(r.path), "status": r.status, **r.tags, **r.swept}
        row["last_step"] = r.last_step
        if r.metrics is not None and not r.metrics.empty:
            m = r.metrics
            row["wall_time_s"] = wall = float(m.wall_time.max())
            # the run's own rate: its steps over its wall time (evaluations included), not
            # the mean of the interval rates, which fast early intervals inflate
            row["steps_per_s"] = r.last_step / wall if r.last_step and wall > 0 else np.nan
            ev = m[(m.phase == "eval") & (m.metric == "success_rate")]
            row["final_eval_success"] = float(ev.value.iloc[-1]) if len(ev) else np.nan
        rows.append(row)
    return pd.DataFrame(rows)


def eval_table(runs: list[Run]) -> pd.DataFrame:
    """Every `vasctk eval` summary of these runs, wide: one row per run, protocol and split."""
    frames = []
    for r in runs:
        for f in sorted((r.path / "eval").glob("*/summary.csv")):
            s = pd.read_csv(f)
            wide = s.pivot(index="split", columns="metric", values="mean").reset_index()
            wide.insert(0, "evaluation", evaluation_label(f.parent))
            wide.insert(0, "group", r.group)
            wide.insert(1, "seed", r.tags.get("seed"))
            wide["episodes"] = wide.split.map(s.groupby("split").n.first())
            frames.append(wide)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def training_eval_table(runs: list[Run]) -> pd.DataFrame:
    """The last evaluation during training (phase ``eval``), mean ± std across seeds."""
    rows = []
    for r in runs:
        if r.metrics is None:
            continue
        ev = r.metrics[r.metrics.phase == "eval"]
        if ev.empty:
            continue
        last = ev[ev.step == ev.step.max()].set_index("metric").value
        rows.append(
            {"group": r.group, "seed": r.tags.get("seed"), "step": int(ev.step.max()), **last}
        )
    if not rows:
        return pd.DataFrame()
    df = pd.DataFrame(rows)
    cols = [
        c
        for c in ("success_rate", "progress", "total_reward", "steps", "safety_violations")
        if c in df
    ]
    out = []
    for group, g in df.groupby("group"):
        row = {"group": group, "seeds": len(g), "step": int(g.step.min())}
        for c in cols:
            row[c] = f"{g[c].mean():.2f} ± {g[c].std(ddof=0):.2f}"
        out.append(row)
    return pd.DataFrame(out)


def reconstruction_pairs(runs: list[Run], out: Path, n: int = 4) -> Path | None:
    """Input / reconstruction pairs (paper Fig. 6b) from the first auto-encoder run."""
    ae = [
        r
        for r in runs
        if r.tags.get("algo") == "dsac_ae" and (r.path / "checkpoints" / "last.pt").is_file()
    ]
    if not ae:
        return None
    import torch

    from ..evaluation.policies import sample_observations
    from ..runs.artifacts import load_agent

    run = ae[0]
    agent, cfg = load_agent(run.path, "last")
    # every 8th frame of inserting while turning: the wire moves along between them
    frames = sample_observations(cfg, 8 * n, policy="forward_turning")[7::8]
    x = torch.as_tensor(np.stack(list(frames)))
    decoder = getattr(agent, "decoder", None)
    assert decoder is not None, f"{run.path}: algo={agent.name} has no decoder"
    with torch.no_grad():
        recon = torch.sigmoid(decoder(agent.encoder(x))).numpy()
    fig, axes = plt.subplots(2, n, figsize=(2.2 * n, 4.6))
    for i in range(n):
        for row, img in ((0, frames[i]), (1, recon[i])):
            rgb = np.zeros((*img.shape[1:], 3))
            rgb[..., 2] = img[0]  # vessel: blue
            rgb[..., 0] = img[1]  # wire: red
            rgb[..., 1] = img[1]
            axes[row, i].imshow(np.clip(rgb, 0, 1))
            axes[row, i].set_axis_off()
        axes[0, i].set_title(f"input {i + 1}", fontsize=8)
        axes[1, i].set_title("reconstruction", fontsize=8)
    title = f"{run.path.name}: {group_labels([run])[run.group]}"
    colours = "vessel blue, wire yellow, white where it lies on the vessel"
    fig.suptitle(f"{title} ({colours})", fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


# What a run directory needs to be reported on again: its composed config (``config.yaml``,
# read by evaluation and the report), Hydra's record of it, the metrics and every
# evaluation summary. Buffers, demonstrations and checkpoints are MBs to GBs and are left.
def baseline_files(paths: list[Path]) -> list[Path]:
    """The scripted policies' episode tables beside the runs (``<path>/baselines/<policy>/``,
    as ``ReportWhenSweepEnds(baselines=...)`` writes them)."""
    return [f for path in paths for f in sorted(Path(path).glob("baselines/*/episodes.csv"))]


def baseline_table(files: list[Path]) -> pd.DataFrame:
    """Per scripted policy and split: episodes, success and its Wilson 95 % interval."""
    from ..evaluation.interval import success_interval

    rows = []
    for f in files:
        ep = pd.read_csv(f, usecols=lambda c: c in ("success", "split"))
        for split, g in ep.groupby("split", sort=False):
            s = success_interval(g.success)
            rows.append({"policy": f.parent.name, "split": split, "episodes": s["episodes"],
                         "mean": s["mean"], "mean_low": s["mean_low"],
                         "mean_high": s["mean_high"]})  # fmt: skip
    return pd.DataFrame(rows, columns=["policy", "split", "episodes", "mean", "mean_low",
                                       "mean_high"])  # fmt: skip


def build_report(paths: list[Path], out_dir: Path, note: str = "", archive: bool = False) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    runs, missing = find_runs(paths)
    if not runs:
        raise FileNotFoundError(
            "no vasctk training runs under "
            + ", ".join(str(p) for p in paths)
            + " (a run directory holds .hydra/overrides.yaml and config.yaml)"
        )
    baselines = baseline_files(paths)
    if archive:
        archive_runs(runs, out_dir)
        for f in baselines:  # the baselines travel with the runs they were measured beside
            copy = out_dir / "runs" / "baselines" / f.parent.name / "episodes.csv"
            copy.parent.mkdir(parents=True, exist_ok=True)
            if f.resolve() != copy.resolve():
                shutil.copyfile(f, copy)
    runs_df = run_table(runs)
    runs_df.to_csv(out_dir / "runs.csv", index=False)
    miss_df = pd.DataFrame(
        [
            {"where": str(m.where), "overrides": " ".join(m.overrides), "reason": m.reason}
            for m in missing
        ]
        + [
            {"where": str(r.path), "overrides": " ".join(r.overrides), "reason": r.status}
            for r in runs
            if r.status != "complete"
        ],
        columns=["where", "overrides", "reason"],
    )
    miss_df.to_csv(out_dir / "missing.csv", index=False)

    curves = pd.concat(
        [
            group_curves(runs, episode_curve, "episode_reward"),
            group_curves(runs, episode_curve, "success"),
            group_curves(runs, train_curve, "reconstruction"),
            group_eval_curves(runs, "success_rate"),
            group_eval_curves(runs, "progress"),
        ],
        ignore_index=True,
    )
    curves.to_csv(out_dir / "curves.csv", index=False)
    ev = eval_table(runs)
    ev.to_csv(out_dir / "eval.csv", index=False)
    train_ev = training_eval_table(runs)
    train_ev.to_csv(out_dir / "training_eval.csv", index=False)

    figures = []
    labels = group_labels(runs)
    for metric, ylabel, title, name in (
        (
            "eval_success_rate",
            "success rate (deterministic evaluation)",
            "Evaluation success during training",
            "eval_success.png",
        ),
        (
            "eval_progress",
            "progress along the correct path",
            "Evaluation progress during training",
            "eval_progress.png",
        ),
        (
            "episode_reward",
            "training reward, mean of the last 10 episodes",
            "Learning curves",
            "reward.png",
        ),
        (
            "success",
            "success rate, last 10 training episodes",
            "Success of the training episodes (exploring policy)",
            "success.png",
        ),
        (
            "reconstruction",
            "reconstruction loss",
            "Auxiliary reconstruction loss",
            "reconstruction.png",
        ),
    ):
        c = curves[curves.metric == metric] if not curves.empty else curves
        if not c.empty:  # a figure of single-seed groups claims no spread over seeds
            several = c.seeds.max() > 1
            title += ", mean over seeds with its 95 % CI" if several else " (one seed a group)"
        bounded = "success" in metric or "progress" in metric
        markers = metric.startswith("eval_")
        limits = (0.0, 1.0) if bounded else None
        if plot_curves(c, ylabel, title, out_dir / name, markers, limits, labels):
            figures.append((title, name))
    held_out = held_out_episodes(runs)
    held_stats = summary_table(held_out)
    held_stats.to_csv(out_dir / "held_out_stats.csv", index=False)
    improvement = improvement_table(held_out)
    improvement.to_csv(out_dir / "improvement.csv", index=False)
    profile_title = "Performance profiles of held-out success (vasctk eval)"
    if plot_performance_profiles(held_out, out_dir / "performance_profile.png", labels):
        figures.append((profile_title, "performance_profile.png"))
    try:
        if reconstruction_pairs(runs, out_dir / "reconstructions.png"):
            figures.append(("Inputs and their reconstructions", "reconstructions.png"))
    except Exception as e:  # an old or damaged checkpoint must not sink the report
        log.warning("reconstruction images skipped: %s", e)

    md = ["# vasctk report", ""]
    if note:
        md += [note, ""]
    md += [f"{len(runs)} runs found under {', '.join(str(p) for p in paths)}.", ""]
    for title, name in figures:
        md += [f"## {title}", "", f"![{title}]({name})", ""]
    shown = ["group", "seed", "evaluation", "split", "episodes", *EVAL_SHOWN]
    ev_md = ev[[c for c in shown if c in ev.columns]] if not ev.empty else ev
    if not ev_md.empty:  # readable group names in the page; the CSVs keep the raw keys
        ev_md = ev_md.assign(group=ev_md.group.map(labels))
    train_ev_md = train_ev
    if not train_ev.empty:
        train_ev_md = train_ev.assign(group=train_ev.group.map(labels))
    md += [
        "## Last evaluation during training",
        "",
        "Deterministic policy, `train.eval_episodes` episodes per run; mean ± std over seeds.",
        "",
        _md_table(train_ev_md),
    ]
    md += ["## Evaluation (`vasctk eval`)", "", "All metrics: eval.csv.", "", _md_table(ev_md)]
    md += held_out_markdown(held_stats, labels)
    base = baseline_table(baselines)
    if not base.empty:
        base.to_csv(out_dir / "baselines.csv", index=False)
        shown_base = base.assign(success=_ci(base, "mean", percent=True))
        md += [
            "## Scripted policies on the same held-out episodes",
            "",
            "The scripted expert (it knows the correct path), always-forward and random under "
            "the runs' evaluation protocol and seeds; success with its Wilson 95 % interval "
            "over the episodes; baselines.csv.",
            "",
            _md_table(shown_base[["policy", "split", "episodes", "success"]]),
        ]
    md += improvement_markdown(improvement, labels)
    md += [
        "## Runs",
        "",
        _md_table(runs_df.drop(columns=["run"]).assign(run=[Path(p).name for p in runs_df.run])),
    ]
    md += ["## Missing or incomplete", "", _md_table(miss_df)]
    text = "\n".join(md)
    (out_dir / "report.md").write_text(text)
    (out_dir / "report.html").write_text(_markdown_to_html(text, out_dir))
    log.info("report on %d runs (%d missing or incomplete) -> %s", len(runs), len(miss_df), out_dir)
    return out_dir / "report.md"
