"""The current results table, generated from the archived studies in ``docs/results``.

``docs/results/current.yaml`` says which study stands for each preset (the archived report
folder, the runs of that preset in it, the held-out evaluation and split, and where the
scripted baselines measured on the same episodes are); every number in the table is read
from those files: the mean success over seeds × episodes with its stratified bootstrap
interval (``held_out_stats.csv``, as ``vasctk report`` wrote it), the seeds' own rates,
the baselines' success on the same episodes, the learner, observation and backend from the
runs' saved configs, and the wall time from their metrics. ``vasctk report summary=true
docs/results`` (``make results``) writes the table into the README, between its
``results-table`` markers, and into ``docs/results/index.md``; a test fails when either
differs from what this module produces.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import yaml

from .runs import ALGORITHMS
from .stats import evaluation_label

BEGIN, END = "<!-- results-table: begin -->", "<!-- results-table: end -->"
MANIFEST = "current.yaml"
BASELINES = ("expert", "forward", "random")
BACKENDS = {"pybullet": "PyBullet", "mujoco": "MuJoCo", "replay": "replay", "serial": "robot"}


class SummaryError(ValueError):
    """An archived study the manifest names that is missing or does not hold the row."""


@dataclass
class Row:
    """One preset's current result, every field read from the archived files."""

    preset: str
    study: str
    learner: str
    backend: str
    seeds: int
    episodes: int
    mean: float
    low: float
    high: float
    seeds_run: list[int]  # each run's seed, in the order of seed_rates
    seed_rates: list[float]
    baselines: dict[str, float]
    minutes: tuple[float, float]
    also: dict[str, float]  # other splits' mean (the train set of a zero-shot study)


def _pct(x: float) -> str:
    return f"{100 * x:.0f}"


def _read(path: Path, what: str) -> pd.DataFrame:
    if not path.is_file():
        raise SummaryError(f"{path} is missing ({what}): rebuild it with `vasctk report`")
    return pd.read_csv(path)


def _row(results: Path, entry: dict) -> Row:
    study = results / entry["study"]
    stats = _read(study / "held_out_stats.csv", "the held-out statistics")
    runs = sorted(p for p in (study / "runs").glob(entry["runs"]) if p.is_dir())
    if not runs:
        raise SummaryError(f"no archived run matches {study / 'runs' / entry['runs']}")
    split = entry.get("split", "paper")

    def stat_of(which: str) -> pd.DataFrame:  # the manifest's evaluation, group and a split
        pick = stats[(stats.evaluation == entry["evaluation"]) & (stats.split == which)]
        return pick[pick.group == entry["group"]] if "group" in entry else pick

    pick = stat_of(split)
    if len(pick) != 1:
        raise SummaryError(
            f"{study / 'held_out_stats.csv'} has {len(pick)} rows for evaluation "
            f"{entry['evaluation']!r}, split {split!r}"
            + (f", group {entry['group']!r}" if "group" in entry else "")
            + ": the manifest must pick exactly one"
        )
    stat = pick.iloc[0]
    configs = [yaml.safe_load((r / "config.yaml").read_text()) for r in runs]
    algos = {c["algo"]["name"] for c in configs}
    backends = {c["backend"]["name"] for c in configs}
    if len(algos) != 1 or len(backends) != 1:
        raise SummaryError(f"the runs {entry['runs']} of {study} mix {algos} on {backends}")
    obs = configs[0]["obs"]
    seen = f"{obs['image_size']} px images" if obs["kind"] == "image" else "path features"
    seed_rates = []
    for r in runs:
        # a checkpoint selected on val names its step in the folder: match by the label
        found = [f for f in sorted((r / "eval").glob("*/episodes.csv"))
                 if evaluation_label(f.parent) == entry["evaluation"]]  # fmt: skip
        where = found[0] if found else r / "eval" / entry["evaluation"] / "episodes.csv"
        table = _read(where, "a run's held-out episodes")
        seed_rates.append(float(table[table.split == split].success.mean()))
    baselines = {}
    for policy in BASELINES:
        table = _read(study / entry["baselines"] / policy / "episodes.csv", f"the {policy}")
        baselines[policy] = float(table[table.split == split].success.mean())
    minutes = [
        pd.read_parquet(r / "metrics.parquet", columns=["wall_time"]).wall_time.max() / 60
        for r in runs
    ]
    return Row(
        preset=entry["preset"],
        study=entry["study"],
        learner=f"{ALGORITHMS.get(algos.pop(), 'unknown learner')}, {seen}",
        backend=BACKENDS.get(backends.pop(), "unknown backend"),
        seeds=int(stat.seeds),
        episodes=int(stat.episodes) // int(stat.seeds),
        mean=float(stat["mean"]),
        low=float(stat.mean_low),
        high=float(stat.mean_high),
        seeds_run=[int(c["seed"]) for c in configs],
        seed_rates=seed_rates,
        baselines=baselines,
        minutes=(min(minutes), max(minutes)),
        also={other: float(stat_of(other).iloc[0]["mean"]) for other in entry.get("also", [])},
    )


def rows(results: Path) -> list[Row]:
    """The current rows, in the manifest's order."""
    manifest = Path(results) / MANIFEST
    if not manifest.is_file():
        raise SummaryError(f"{manifest} is missing: it lists the study behind each preset")
    return [_row(Path(results), entry) for entry in yaml.safe_load(manifest.read_text())]


def _minutes(span: tuple[float, float]) -> str:
    low, high = math.floor(span[0]), math.ceil(span[1])
    return str(high) if high - low <= 1 else f"{low}–{high}"


def table(found: list[Row], link: str = "") -> str:
    """The markdown table; ``link``: the path prefix of the studies' report pages."""
    head = (
        "| preset | learner, observation | backend | seeds × episodes | held-out success "
        "| expert / forward / random | minutes a run |\n|---|---|---|---|---|---|---|\n"
    )
    lines = []
    for r in found:
        preset = f"[{r.preset}]({link}{r.study}/report.md)" if link else r.preset
        success = f"{_pct(r.mean)} % [{_pct(r.low)}, {_pct(r.high)}]"
        if r.also:
            success += " (" + ", ".join(f"{k} set {_pct(v)} %" for k, v in r.also.items()) + ")"
        base = " / ".join(_pct(r.baselines[p]) for p in BASELINES) + " %"
        lines.append(
            f"| {preset} | {r.learner} | {r.backend} | {r.seeds} × {r.episodes} | {success} "
            f"| {base} | {_minutes(r.minutes)} |"
        )
    return head + "\n".join(lines) + "\n"


def index_page(found: list[Row]) -> str:
    """``docs/results/index.md``: the table, each study linked, and the seeds' own rates."""
    seeds = "\n".join(
        f"- {r.preset}: " + " / ".join(_pct(s) for s in r.seed_rates) + " % "
        f"(seeds {', '.join(str(k) for k in r.seeds_run)}), "
        f"[report]({r.study}/report.md)"
        for r in found
    )
    return (
        "# Current results\n\n"
        "Generated by `make results` from the archived studies listed in "
        f"`docs/results/{MANIFEST}`; do not edit by hand. Success on held-out episodes "
        "(deterministic policy, the best checkpoint), the mean over seeds × episodes with "
        "its 95 % stratified bootstrap interval, and the scripted policies on the same "
        "episodes. Wall time of one run on an AMD EPYC, 2 cores, shared with the study's "
        "other runs. The dated history of every study is in [the study log](history.md).\n\n"
        + table(found)
        + "\nThe seeds' own rates:\n\n"
        + seeds
        + "\n"
    )


def readme_with_table(readme: str, found: list[Row]) -> str:
    """``readme`` with the text between its markers replaced by the table."""
    if BEGIN not in readme or END not in readme:
        raise SummaryError(f"README.md has no {BEGIN} … {END} markers around its table")
    before, rest = readme.split(BEGIN, 1)
    after = rest.split(END, 1)[1]
    return f"{before}{BEGIN}\n{table(found, link='docs/results/')}{END}{after}"


def write_summary(results: Path, readme: Path) -> list[Path]:
    """Rebuild the README's table and ``docs/results/index.md``; the files written."""
    found = rows(results)
    index = Path(results) / "index.md"
    index.write_text(index_page(found))
    readme.write_text(readme_with_table(readme.read_text(), found))
    return [readme, index]
