"""The guidewire-navigation environment, independent of any RL framework (numpy in, out), put
together from the parts it is given ([`vasctk.env.make`][vasctk.env.make] builds them from a
config)."""

from __future__ import annotations

import logging
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..config.schema import EnvConfig
from ..phantoms.tracking import PathTracker, StepInfo
from ..phantoms.tree import PAPER_PX_MM, VesselTree
from ..physics.backend import Backend, StartState, Telemetry
from .rewards import Reward
from .spaces import ContinuousActions, DiscreteActions, Observation

log = logging.getLogger(__name__)


@dataclass
class StepResult:
    observation: np.ndarray
    reward: float
    terminated: bool
    truncated: bool
    info: dict


class Termination:
    """When an episode ends. Terminated: at the target, out of the model, at the backend's
    safety stop (a real robot's current limit), and with ``env.end_on_unsafe`` over the force
    threshold. Truncated: at ``env.max_steps`` or at the end of a recording."""

    def __init__(self, max_steps: int, force_threshold: float, end_on_unsafe: bool) -> None:
        self.max_steps, self.force_threshold = max_steps, force_threshold
        self.end_on_unsafe = end_on_unsafe

    @classmethod
    def from_config(cls, env: EnvConfig, force_threshold: float) -> Termination:
        return cls(env.max_steps, force_threshold, env.end_on_unsafe)

    def __call__(self, tel: Telemetry, cur: StepInfo, steps: int) -> tuple[bool, bool]:
        unsafe = tel.safety_stop or (self.end_on_unsafe and tel.force > self.force_threshold)
        terminated = cur.reached_target or not cur.in_model or unsafe
        truncated = (not terminated) and (steps >= self.max_steps or tel.end_of_data)
        return bool(terminated), bool(truncated)


class GuidewireEnv:
    """Phantom + backend + tracker + observation + actions + reward + termination, each a part it is
    given ([`vasctk.env.make.make_env`][vasctk.env.make.make_env] builds them from a config).

    Episodes start with the tip 10-15 px past the outset and a random rotation (paper Sec. 2.1);
    ``termination`` says when they end. ``tracker_for`` and ``observation_for`` build the
    target-dependent parts, so [`set_target`][vasctk.env.core.GuidewireEnv.set_target] can aim at
    another target.
    """

    def __init__(
        self,
        phantom: VesselTree,
        backend: Backend,
        *,
        actions: DiscreteActions | ContinuousActions,
        reward: Reward,
        termination: Termination,
        tracker_for: Callable[[int], PathTracker],
        observation_for: Callable[[PathTracker], Observation],
        env: EnvConfig,
        target_index: int = 0,
    ) -> None:
        self.phantom, self.backend, self.cfg = phantom, backend, env
        self.actions, self.reward, self.termination = actions, reward, termination
        self._tracker_for, self._observation_for = tracker_for, observation_for
        self.set_target(target_index)
        self.rng = np.random.default_rng()
        self.steps = 0
        self._info: StepInfo | None = None
        self._tel: Telemetry | None = None
        self._prev_action = np.zeros(2)
        self._best_s = 0.0

    def set_target(self, index: int) -> None:
        """Aim at another target of the same phantom (takes effect at the next reset)."""
        self.target_index = index
        self.tracker = self._tracker_for(index)
        self.observe = self._observation_for(self.tracker)
        self._info = None

    @property
    def observation_shape(self) -> tuple[int, ...]:
        return tuple(self.observe.shape)

    def seed(self, seed: int | None) -> None:
        self.rng = np.random.default_rng(seed)

    def reset(self, seed: int | None = None) -> tuple[np.ndarray, dict]:
        if seed is not None:
            self.seed(seed)
        lo, hi = self.cfg.start_min_px, self.cfg.start_max_px
        start = StartState(
            insertion=float(self.rng.uniform(lo, hi)) * PAPER_PX_MM,
            rotation=float(self.rng.uniform(0.0, 2 * np.pi)),
        )
        self._tel = self.backend.reset(start)
        self.steps = 0
        self._best_s = 0.0
        self._prev_action = np.zeros(2)
        self._info = self.tracker.query(self._tel, 0.0)
        self._best_s = self._info.path_s if self._info.on_path else 0.0
        if hasattr(self.observe, "reset"):
            self.observe.reset()
        return self.observe(self._tel, self._info, self._prev_action), self._info_dict(
            self._info, {}
        )

    def step(self, action) -> StepResult:
        if self._info is None:
            raise RuntimeError("call reset() before step()")
        command = self.actions.command(action)
        self.last_command = command  # what the robot was sent (recordings keep it)
        prev_tel, prev = self.telemetry, self._info
        tel = self.backend.step(command, self.cfg.action_interval)
        cur = self.tracker.query(tel, self._best_s)
        cur.tip_movement = float(np.linalg.norm(tel.tip - prev_tel.tip))
        cur.rotation_change = float(tel.rotation - prev_tel.rotation)
        if cur.on_path:
            self._best_s = max(self._best_s, cur.path_s)
        total, parts = self.reward(prev, cur)
        self.steps += 1
        terminated, truncated = self.termination(tel, cur, self.steps)
        if tel.diverged:
            # the simulator blew up: not an outcome of the action, so no reward and no
            # terminal state to learn from, just the end of the episode
            total, parts = 0.0, {k: 0.0 for k in parts}
            terminated, truncated = False, True
        self._prev_action = self.actions.as_vector(action)
        obs = self.observe(tel, cur, self._prev_action)
        self._tel, self._info = tel, cur
        info = self._info_dict(cur, parts)
        info.update(tel.extras)
        if tel.diverged:
            info["diverged"] = 1.0
        return StepResult(obs, total, bool(terminated), bool(truncated), info)

    def _info_dict(self, info: StepInfo, parts: dict) -> dict:
        d = info.as_dict()
        d.update({f"reward_{k}": v for k, v in parts.items()})
        d["success"] = float(info.reached_target)
        return d

    @property
    def telemetry(self) -> Telemetry:
        """What the backend reported after the last reset or step."""
        if self._tel is None:
            raise RuntimeError("call reset() before reading the telemetry")
        return self._tel

    @property
    def step_info(self) -> StepInfo | None:
        """Where the tip is relative to the correct path after the last reset or step."""
        return self._info

    def close(self) -> None:
        self.backend.close()
