"""Training across anatomies (thesis Sec. 3.1): a new anatomy and target every episode."""

from __future__ import annotations

from typing import TYPE_CHECKING, TypeAlias, Union

import numpy as np

if TYPE_CHECKING:
    from .core import GuidewireEnv, StepResult


class AnatomySetEnv:
    """One [`GuidewireEnv`][vasctk.env.multi.GuidewireEnv] per anatomy of a set, built once (each
    has its own physics world); every reset moves to the next (anatomy, target) pair, in order
    (``cycle``) or drawn at random from the episode seed (``random``). Same interface as
    GuidewireEnv."""

    def __init__(self, envs: list[GuidewireEnv], pairs: list[tuple[int, int]], order: str):
        shapes = {e.observation_shape for e in envs}
        if len(shapes) != 1:
            raise ValueError(f"anatomies give different observation shapes {shapes}")
        self.envs, self.pairs, self.order = envs, pairs, order
        self.rng = np.random.default_rng()
        self._next = 0
        self.current = envs[0]

    def __getattr__(self, name: str):
        # the rest of the GuidewireEnv interface (actions, phantom, tracker, telemetry,
        # steps, last_command, ...) is the current anatomy's
        if name == "current":  # not set yet: no recursion during construction
            raise AttributeError(name)
        return getattr(self.current, name)

    def seed(self, seed: int | None) -> None:
        self.rng = np.random.default_rng(seed)
        for e in self.envs:
            e.seed(seed)

    def reset(self, seed: int | None = None) -> tuple[np.ndarray, dict]:
        if seed is not None:
            self.seed(seed)
        if self.order == "random":
            k = int(self.rng.integers(len(self.pairs)))
        else:
            k, self._next = self._next, (self._next + 1) % len(self.pairs)
        env_i, target = self.pairs[k]
        self.current = self.envs[env_i]
        if self.current.target_index != target:
            self.current.set_target(target)
        obs, info = self.current.reset(seed=None if seed is None else int(self.rng.integers(2**31)))
        info["anatomy"], info["target"] = self.current.phantom.name, target
        return obs, info

    def step(self, action) -> StepResult:
        return self.current.step(action)

    def close(self) -> None:
        for e in self.envs:
            e.close()


Env: TypeAlias = Union["GuidewireEnv", AnatomySetEnv]
"""What ``make_env`` gives: one env, or one over an anatomy set (the same interface)."""
