"""A report's copy of its runs' tidy data (``archive=true``): configs, metrics, evaluation
summaries and episodes, no buffers or checkpoints, so the report can be rebuilt after the
run directories are gone."""

from __future__ import annotations

import logging
import re
import shutil
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from .runs import GROUP_KEYS, Run

log = logging.getLogger(__name__)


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
