"""The guidewire-navigation environment, independent of any RL framework (numpy in, out)."""

from __future__ import annotations

import logging
from dataclasses import dataclass

import numpy as np

from ..config.schema import ActionConfig, EnvConfig, ObsConfig, RewardConfig
from ..phantoms.tracking import PathTracker, StepInfo
from ..phantoms.tree import PAPER_PX_MM, VesselTree
from ..physics.backend import Backend, StartState, Telemetry
from .rewards import make_reward
from .spaces import make_actions, make_observation

log = logging.getLogger(__name__)


@dataclass
class StepResult:
    observation: np.ndarray
    reward: float
    terminated: bool
    truncated: bool
    info: dict


class GuidewireEnv:
    """Phantom + backend + tracker + observation + reward + termination.

    Episodes start with the tip 10-15 px past the outset and a random rotation (paper Sec.
    2.1); they end at the target or out of the model (terminated) or at ``max_steps``
    (truncated).
    """

    def __init__(
        self,
        phantom: VesselTree,
        backend: Backend,
        obs: ObsConfig,
        action: ActionConfig,
        reward: RewardConfig,
        env: EnvConfig,
        target_index: int = 0,
    ) -> None:
        self.phantom, self.backend, self.cfg = phantom, backend, env
        self._obs_cfg, self._target_radius_px = obs, reward.target_radius_px
        self._force_threshold = reward.force_threshold
        self.set_target(target_index)
        self.actions = make_actions(action, env.action_interval)
        self.reward = make_reward(reward)
        self.rng = np.random.default_rng()
        self.steps = 0
        self._info: StepInfo | None = None
        self._tel: Telemetry | None = None
        self._prev_action = np.zeros(2)
        self._best_s = 0.0

    def set_target(self, index: int) -> None:
        """Aim at another target of the same phantom (takes effect at the next reset)."""
        self.target_index = index
        self.tracker = PathTracker(self.phantom, index, target_radius_px=self._target_radius_px)
        self.observe = make_observation(self._obs_cfg, self.phantom, self.tracker)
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
        prev_tel, prev = self._tel, self._info
        tel = self.backend.step(command, self.cfg.action_interval)
        cur = self.tracker.query(tel, self._best_s)
        cur.tip_movement = float(np.linalg.norm(tel.tip - prev_tel.tip))
        cur.rotation_change = float(tel.rotation - prev_tel.rotation)
        if cur.on_path:
            self._best_s = max(self._best_s, cur.path_s)
        alignment = float(np.dot(tel.tip_direction, self.tracker.directions[cur.path_index]))
        radius_cm = float(self.tracker.radius[cur.path_index]) / 10.0
        total, parts = self.reward(prev, cur, alignment=alignment, radius_cm=radius_cm)
        self.steps += 1
        unsafe = tel.safety_stop or (self.cfg.end_on_unsafe and tel.force > self._force_threshold)
        terminated = cur.reached_target or not cur.in_model or unsafe
        truncated = (not terminated) and (self.steps >= self.cfg.max_steps or tel.end_of_data)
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
    def telemetry(self) -> Telemetry | None:
        return self._tel

    @property
    def step_info(self) -> StepInfo | None:
        """Where the tip is relative to the correct path after the last reset or step."""
        return self._info

    def close(self) -> None:
        self.backend.close()


def make_env(cfg):
    """The env a composed :class:`~vasctk.config.schema.Config` describes:
    ``phantom.name=set:<train|val|test>`` gives a :class:`~vasctk.env.multi.AnatomySetEnv`
    over that anatomy set, anything else one :class:`GuidewireEnv`."""
    from .. import phantoms

    if cfg.phantom.name.startswith("set:"):
        from .multi import AnatomySetEnv

        return AnatomySetEnv.from_config(cfg)
    if cfg.backend.calibrated_phantom():
        # the real plate is the calibrated one, whatever `phantom` says
        backend = cfg.backend.build(None, cfg.action.kind)
        tree = backend.phantom
        tree.correct_path(cfg.phantom.target)
    else:
        tree = phantoms.load(cfg.phantom)
        backend = cfg.backend.build(tree, cfg.action.kind)
    return GuidewireEnv(
        tree, backend, cfg.obs, cfg.action, cfg.reward, cfg.env, target_index=cfg.phantom.target
    )
