"""Tidy metrics: one row per (step, phase, metric) in ``metrics.parquet``, tagged per run."""

from __future__ import annotations

import logging
import time
from collections import deque
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from .loggers import Trackers

if TYPE_CHECKING:
    from tensordict import TensorDictBase

    from ..config.schema import Config

log = logging.getLogger(__name__)

COLUMNS = ["step", "wall_time", "phase", "metric", "value"]


def run_tags(cfg: Config) -> dict[str, str | int]:
    """The config choices a report groups runs by."""
    return {
        "algo": cfg.algo.name,
        "aux_loss": cfg.algo.reconstruction(),
        "reward": cfg.reward.name,
        "phantom": cfg.phantom.name,
        "obs": cfg.obs.kind,
        "seed": int(cfg.seed),
    }


class MetricsWriter:
    """Collects rows in memory and rewrites the parquet file on ``flush``.

    A whole rewrite keeps the file a single valid parquet at every moment (written to a
    temporary name, then renamed), so a crash never leaves a half-written table.
    On resume the existing rows are read back and kept up to ``resume_at``, the step of the
    checkpoint the run continues from: rows logged after it (by a run killed before its next
    checkpoint) describe steps that will be run again, and would appear twice. They move to
    ``<name>_after_checkpoint.parquet`` beside it, not deleted.
    """

    def __init__(
        self,
        path: Path,
        tags: dict,
        start_time: float | None = None,
        trackers: Trackers | None = None,
        resume_at: int | None = None,
    ) -> None:
        self.path, self.tags = Path(path), tags
        self.rows: list[dict] = []
        self.t0 = time.time() if start_time is None else start_time
        self._offset = 0.0
        if self.path.exists():
            old = pd.read_parquet(self.path)
            if resume_at is not None:
                old = self._set_aside_rows_after(old, resume_at)
            self.rows = old[COLUMNS].to_dict("records")
            self._offset = float(old["wall_time"].max()) if len(old) else 0.0
        self.trackers = trackers  # csv / tensorboard / W&B / MLflow: a copy of every row

    def _set_aside_rows_after(self, old: pd.DataFrame, step: int) -> pd.DataFrame:
        is_late = old["step"] > step
        if not is_late.any():
            return old
        aside = self.path.with_name(f"{self.path.stem}_after_checkpoint.parquet")
        earlier = [pd.read_parquet(aside)] if aside.exists() else []
        pd.concat([*earlier, old[is_late]], ignore_index=True).to_parquet(aside, index=False)
        log.warning(
            "%d metric rows after step %d (the checkpoint this run resumes from) were set "
            "aside in %s: those steps are run again",
            int(is_late.sum()),
            step,
            aside,
        )
        return old[~is_late]

    def wall_time(self) -> float:
        return self._offset + time.time() - self.t0

    def log(self, step: int, phase: str, values: dict[str, float]) -> None:
        wall = self.wall_time()
        for k, v in values.items():
            self.rows.append(
                {
                    "step": int(step),
                    "wall_time": wall,
                    "phase": phase,
                    "metric": k,
                    "value": float(v),
                }
            )
            if self.trackers is not None:
                self.trackers.log_scalar(f"{phase}/{k}", float(v), step=int(step))

    def frame(self) -> pd.DataFrame:
        df = pd.DataFrame(self.rows, columns=COLUMNS)
        for k, v in self.tags.items():
            df[k] = v
        return df

    def flush(self) -> None:
        tmp = self.path.with_suffix(".parquet.tmp")
        self.frame().to_parquet(tmp, index=False)
        tmp.replace(self.path)
        if self.trackers is not None:
            self.trackers.flush()

    def close(self) -> None:
        self.flush()
        if self.trackers is not None:
            self.trackers.close()


class EpisodeStats:
    """The collected episodes' returns and successes: each a metrics row, the last 10 (the
    paper's "last 10 trajectories") averaged in the train rows."""

    def __init__(self, metrics: MetricsWriter) -> None:
        self.metrics = metrics
        self.returns: deque[float] = deque(maxlen=10)
        self.successes: deque[float] = deque(maxlen=10)

    def record(self, batch: TensorDictBase, env_steps: int) -> int:
        """Log the episodes that ended in ``batch``; returns how many did."""
        done = batch["next", "done"].reshape(-1)
        if not done.any():
            return 0
        returns = batch["next", "episode_reward"].reshape(-1)[done]
        success = batch["next", "success"].reshape(-1)[done]
        lengths = batch["next", "step_count"].reshape(-1)[done]
        for r, s, n in zip(returns.tolist(), success.tolist(), lengths.tolist(), strict=True):
            self.returns.append(r)
            self.successes.append(float(s))
            self.metrics.log(
                env_steps,
                "episode",
                {"episode_reward": r, "success": float(s), "episode_steps": n},
            )
        return len(returns)

    def last10(self) -> dict[str, float]:
        if not self.returns:
            return {}
        return {
            "mean_reward_last10": float(np.mean(self.returns)),
            "success_rate_last10": float(np.mean(self.successes)),
        }
