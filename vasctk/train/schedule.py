"""When training logs, evaluates and saves: each every so many env steps from where the run
starts (a resumed run counts from its checkpoint), never when its interval is 0."""

from __future__ import annotations

import math
import time

from ..config.schema import TrainConfig


class Schedule:
    """``due(kind, env_steps)``: whether the ``log``, ``eval`` or ``checkpoint`` interval has
    passed, moving that kind's next time on when it has."""

    def __init__(self, train: TrainConfig, start: int) -> None:
        self.every = {
            "log": train.log_every,
            "eval": train.eval_every,
            "checkpoint": train.checkpoint_every,
        }
        self.next = {k: start + v if v > 0 else math.inf for k, v in self.every.items()}

    def due(self, kind: str, env_steps: int) -> bool:
        if env_steps < self.next[kind]:
            return False
        self.next[kind] += self.every[kind]
        return True

    def last(self, kind: str) -> float:
        """The env steps at which ``kind`` was last due (or where the run started)."""
        return self.next[kind] - self.every[kind]


class Rates:
    """Env steps and updates per second since the last reading."""

    def __init__(self, env_steps: int, updates: int) -> None:
        self.t, self.env_steps, self.updates = time.perf_counter(), env_steps, updates

    def read(self, env_steps: int, updates: int) -> tuple[float, float]:
        now = time.perf_counter()
        dt = max(now - self.t, 1e-9)
        rates = (env_steps - self.env_steps) / dt, (updates - self.updates) / dt
        self.t, self.env_steps, self.updates = now, env_steps, updates
        return rates
