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

import base64
import html
import logging
import re
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import markdown
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from .runs import ALGORITHMS, GROUP_KEYS, Run, find_runs
from .stats import (
    RESAMPLES,
    across_seeds,
    evaluation_label,
    held_out_episodes,
    improvement_table,
    plot_performance_profiles,
    summary_table,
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
ARCHIVED = ("config.yaml", ".hydra/config.yaml", ".hydra/overrides.yaml", ".hydra/hydra.yaml")
ARCHIVED_GLOBS = (
    "metrics.parquet",
    "eval/*/summary.csv",
    "eval/*/episodes.csv",
    "eval/*/selection.csv",
)


def archive_name(run: Run) -> str:
    """``dsac_ae-focal-dense-fig1-image-seed0``: the group and seed, readable in a listing."""
    parts = [re.sub(r"[^\w.+-]", "_", str(run.tags.get(k, "unknown"))) for k in GROUP_KEYS]
    # a swept setting by its last name: algo.precision=bf16 → precision_bf16
    parts += [re.sub(r"[^\w.+-]", "_", f"{k.split('.')[-1]}_{v}") for k, v in run.swept.items()]
    return "-".join([*parts, f"seed{run.tags.get('seed', 'unknown')}"])


def archive_runs(runs: list[Run], out_dir: Path) -> Path:
    """Copy the tidy data of each run into ``out_dir/runs/<group>-seed<s>/`` (replacing an
    earlier archive of the same name); returns the archive folder."""
    root = out_dir / "runs"
    taken: set[str] = set()
    for run in runs:
        name = base = archive_name(run)
        n = 1
        while name in taken:  # two runs of one group and seed (a repeat): keep both
            n += 1
            name = f"{base}-{n}"
        taken.add(name)
        dest = root / name
        if run.path.resolve() == dest.resolve():
            continue  # reporting on the archive itself
        if dest.exists():
            shutil.rmtree(dest)
        files = [run.path / f for f in ARCHIVED if (run.path / f).is_file()]
        for pattern in ARCHIVED_GLOBS:
            files += sorted(run.path.glob(pattern))
        for f in files:
            target = dest / f.relative_to(run.path)
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(f, target)
    log.info("tidy data of %d runs archived -> %s", len(runs), root)
    return root


def _ci(df: pd.DataFrame, col: str, percent: bool) -> pd.Series:
    """``col`` with its interval (``col``_low, ``col``_high) as text: "95 % [90, 100]"; an
    interval that cannot be resampled (a group of one seed) reads "[no interval: one seed]"."""

    def text(r: pd.Series) -> str:
        scale, fmt, unit = (100, ".0f", " %") if percent else (1, ".2f", "")
        point = f"{scale * r[col]:{fmt}}{unit}"
        if np.isnan(r[col + "_low"]):
            return f"{point} [no interval: one seed]"
        return f"{point} [{scale * r[col + '_low']:{fmt}}, {scale * r[col + '_high']:{fmt}}]"

    return df.apply(text, axis=1)


def _md_table(df: pd.DataFrame) -> str:
    if df.empty:
        return "(none)\n"
    cols = list(df.columns)
    lines = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, row in df.iterrows():
        cells = []
        for c in cols:
            v = row[c]
            cells.append(f"{v:.3g}" if isinstance(v, float) else str(v))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _markdown_to_html(md: str, out_dir: Path) -> str:
    """A standalone page: Python-Markdown with tables, each image inlined as a data URI so
    the page can be mailed or attached on its own."""

    def inline(m: re.Match) -> str:
        data = base64.b64encode((out_dir / html.unescape(m.group(1))).read_bytes()).decode()
        return f'src="data:image/png;base64,{data}"'

    # the report holds no HTML of its own: a "<run dir>" in a note or an override is text
    page = markdown.markdown(md.replace("<", "&lt;"), extensions=["tables"])
    body = re.sub(r'src="([^":]+\.png)"', inline, page)
    style = (
        "body{font-family:sans-serif;max-width:1000px;margin:2em auto}"
        "table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #ccc;padding:3px 6px}"
        "img{max-width:100%}"
    )
    head = f"<meta charset='utf-8'><title>vasctk report</title><style>{style}</style>"
    return f"<!doctype html><html><head>{head}</head><body>{body}</body></html>\n"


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


def held_out_markdown(held_stats: pd.DataFrame, labels: dict[str, str]) -> list[str]:
    """The report's section on held-out success across seeds: mean and IQM with CIs."""
    if held_stats.empty:
        return []
    shown_stats = held_stats.assign(
        group=held_stats.group.map(labels),
        mean=_ci(held_stats, "mean", percent=True),
        iqm=_ci(held_stats, "iqm", percent=True),
    ).rename(columns={"mean": "mean success [95 % CI]", "iqm": "IQM [95 % CI]"})
    shown_stats = shown_stats[["group", "evaluation", "split", "seeds", "episodes",
                               "mean success [95 % CI]", "IQM [95 % CI]"]]  # fmt: skip
    return [
        "## Held-out success across seeds",
        "",
        "The mean and the interquartile mean (IQM) of the seeds' held-out success rates, "
        "each with a 95 % stratified bootstrap confidence interval (episodes resampled "
        f"within each seed, scipy, {RESAMPLES} resamples); held_out_stats.csv.",
        "",
        _md_table(shown_stats),
    ]


def improvement_markdown(improvement: pd.DataFrame, labels: dict[str, str]) -> list[str]:
    """The report's section on the probability of improvement between its groups."""
    if improvement.empty:
        return []
    shown_pairs = pd.DataFrame({
        "X": improvement.X.map(labels), "Y": improvement.Y.map(labels),
        "evaluation": improvement.evaluation, "split": improvement.split,
        "seeds X / Y": [f"{a} / {b}" for a, b in zip(improvement.seeds_x,
                                                     improvement.seeds_y, strict=True)],
        "P(X > Y) [95 % CI]": _ci(improvement, "p", percent=False),
    })  # fmt: skip
    return [
        "## Probability of improvement",
        "",
        "P(X > Y): the chance that a seed of X scores above a seed of Y on the same "
        "evaluation (ties count half), with its 95 % bootstrap CI over the seeds; "
        "improvement.csv.",
        "",
        _md_table(shown_pairs),
    ]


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
