"""Gymnasium face of :class:`~vasctk.env.core.GuidewireEnv`, registered as
``vasctk/GuidewireNav-v0`` (passes ``gymnasium.utils.env_checker.check_env``)."""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .core import GuidewireEnv
from .spaces import DiscreteActions

ENV_ID = "vasctk/GuidewireNav-v0"


class GuidewireGymEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"]}  # noqa: RUF012 - gymnasium API

    def __init__(
        self,
        core: GuidewireEnv | None = None,
        cfg: Any = None,
        render_mode: str | None = None,
        pixel_max: int = 1,
    ) -> None:
        """``pixel_max``: the value of a lit pixel in image observations, 1 (vasctk's own
        learners, the paper's binary images) or 255 (what Stable-Baselines3's ``CnnPolicy``
        and most pixel pipelines expect)."""
        if pixel_max not in (1, 255):
            raise ValueError(f"pixel_max={pixel_max}: use 1 (binary images) or 255 (8-bit)")
        self.pixel_max = pixel_max
        if core is None:
            from ..config.compose import compose
            from .core import make_env

            core = make_env(cfg if cfg is not None else compose([]))
        self.core = core
        self.render_mode = render_mode
        shape = core.observation_shape
        if len(shape) == 3:
            self.observation_space = spaces.Box(0, pixel_max, shape=shape, dtype=np.uint8)
        else:
            self.observation_space = spaces.Box(-np.inf, np.inf, shape=shape, dtype=np.float32)
        if isinstance(core.actions, DiscreteActions):
            self.action_space = spaces.Discrete(core.actions.n)
        else:
            self.action_space = spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32)
        self._last_obs: np.ndarray | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is None:
            seed = int(self.np_random.integers(2**31))
        obs, info = self.core.reset(seed=seed)
        self._last_obs = obs
        return self._scaled(obs), info

    def step(self, action):
        res = self.core.step(action)
        self._last_obs = res.observation
        return self._scaled(res.observation), res.reward, res.terminated, res.truncated, res.info

    def _scaled(self, obs: np.ndarray) -> np.ndarray:
        if self.pixel_max == 1 or obs.dtype != np.uint8:
            return obs
        return obs * np.uint8(255)

    def render(self) -> np.ndarray | None:
        if self.render_mode != "rgb_array" or self._last_obs is None:
            return None
        img = (
            self.core.observe.wire_image(self.core.telemetry)
            if hasattr(self.core.observe, "wire_image")
            else None
        )
        vessel = getattr(self.core.observe, "vessel", None)
        if img is None or vessel is None:
            return None
        rgb = np.zeros((*img.shape, 3), np.uint8)
        rgb[vessel > 0] = (90, 90, 90)
        rgb[img > 0] = (255, 60, 60)
        return rgb

    def close(self) -> None:
        self.core.close()


def register() -> None:
    if ENV_ID not in gym.registry:
        gym.register(id=ENV_ID, entry_point="vasctk.env.gym_env:GuidewireGymEnv")


register()
