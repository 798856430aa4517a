"""Gymnasium face of [`GuidewireEnv`][vasctk.env.core.GuidewireEnv], registered as
``vasctk/GuidewireNav-v0`` by ``import vasctk`` (passes
``gymnasium.utils.env_checker.check_env``)."""

from __future__ import annotations

from typing import Any

import cv2
import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..config.compose import compose
from .make import make_env
from .multi import Env
from .spaces import DiscreteActions, ImageObservation

RENDER_PX = 256  # render()'s image side, whatever the observation's size


class GuidewireGymEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"]}  # noqa: RUF012 - gymnasium API

    def __init__(
        self,
        core: Env | None = None,
        cfg: Any = None,
        render_mode: str | None = None,
        pixel_max: int = 1,
        *,
        phantom: str | None = None,
        backend: str | None = None,
        obs: str | None = None,
        action: str | None = None,
        reward: str | None = None,
        experiment: str | None = None,
        max_steps: int | None = None,
        end_on_unsafe: bool | None = None,
        force_threshold: float | None = None,
        target_radius_px: float | None = None,
        action_interval: float | None = None,
        overrides: list[str] | tuple[str, ...] = (),
    ) -> None:
        """The env of ``core``, or one built from ``cfg``, or from the config tree with the
        named config groups chosen (``obs="state", phantom="fig8"``), the env's own keys
        set (``max_steps=200``: ``env.max_steps``, the one episode limit; ``end_on_unsafe``,
        ``force_threshold``, ``target_radius_px``, ``action_interval``) and ``overrides``
        applied (``["obs.image_size=64"]``: any key, as on the command line); an unknown
        option or key fails, naming it. (Named keywords, not ``**kwargs``: wrappers such
        as TorchRL's ``GymEnv`` pass their own keywords to envs whose signature takes any.)

        ``pixel_max``: the value of a lit pixel in image observations, 1 (vasctk's own
        learners, the paper's binary images) or 255 (what Stable-Baselines3's ``CnnPolicy``
        and most pixel pipelines expect)."""
        if pixel_max not in (1, 255):
            raise ValueError(f"pixel_max={pixel_max}: use 1 (binary images) or 255 (8-bit)")
        self.pixel_max = pixel_max
        groups = {"phantom": phantom, "backend": backend, "obs": obs, "action": action,
                  "reward": reward, "experiment": experiment}  # fmt: skip
        chosen = {k: v for k, v in groups.items() if v is not None}
        env_keys = {"max_steps": max_steps, "end_on_unsafe": end_on_unsafe,
                    "force_threshold": force_threshold, "target_radius_px": target_radius_px,
                    "action_interval": action_interval}  # fmt: skip
        overrides = [
            *(f"env.{k}={str(v).lower() if isinstance(v, bool) else v}"
              for k, v in env_keys.items() if v is not None),
            *overrides,
        ]  # fmt: skip
        if (chosen or overrides) and (core is not None or cfg is not None):
            raise ValueError(
                "GuidewireGymEnv: pass a core or a cfg, or config choices "
                f"({chosen}, {list(overrides)}), not both"
            )
        if core is None:
            core = make_env(cfg if cfg is not None else compose(list(overrides), **chosen))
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
        self._view: ImageObservation | None = None  # render()'s camera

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
        """An RGB top view of the plate (``render_mode="rgb_array"``), whatever the
        observation: the lumen grey, the wire red, the target green, ``RENDER_PX`` square;
        None before the first reset or in another render mode."""
        if self.render_mode != "rgb_array" or self._last_obs is None:
            return None
        tree = self.core.phantom
        if self._view is None or self._view.tree is not tree:
            self._view = ImageObservation(tree, RENDER_PX)
        view = self._view
        rgb = np.zeros((RENDER_PX, RENDER_PX, 3), np.uint8)
        rgb[view.vessel > 0] = (90, 90, 90)
        rgb[view.wire_image(self.core.telemetry) > 0] = (255, 60, 60)
        target = tree.nodes[tree.targets[self.core.target_index]][:2]
        col, row = tree.to_pixels(target, view.sx, view.sy, RENDER_PX)
        cv2.circle(rgb, (int(round(col)), int(round(row))), 3, (60, 220, 60), 1)
        return rgb

    def close(self) -> None:
        self.core.close()
