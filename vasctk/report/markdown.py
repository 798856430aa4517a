"""The report's text: tables as Markdown, intervals as text, the HTML page with its plots
embedded."""

from __future__ import annotations

import base64
import html
import logging
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import markdown
import numpy as np
import pandas as pd

from .stats import (
    RESAMPLES,
)

log = logging.getLogger(__name__)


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
