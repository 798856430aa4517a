"""Record episodes through the normal env, whatever backend is behind it."""

from __future__ import annotations

import dataclasses
import logging
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from omegaconf import OmegaConf
from tqdm import tqdm

from ..env.core import StepResult
from ..env.make import make_env
from ..env.multi import Env
from ..physics.backend import Telemetry
from ..recordings.format import RecordingWriter
from .policies import start_episode

if TYPE_CHECKING:
    from ..config.schema import Config
    from .policies import Policy

log = logging.getLogger(__name__)


def telemetry_arrays(tel: Telemetry) -> dict[str, np.ndarray | np.float64]:
    out: dict[str, np.ndarray | np.float64] = {
        "tip": np.asarray(tel.tip, dtype=np.float64),
        "tip_direction": np.asarray(tel.tip_direction, dtype=np.float64),
        "force": np.float64(tel.force),
        "insertion": np.float64(tel.insertion),
        "rotation": np.float64(tel.rotation),
        "time": np.float64(tel.time),
    }
    if tel.wire_points is not None:
        out["wire_points"] = np.asarray(tel.wire_points, dtype=np.float64)
    if tel.bend_angles is not None:
        out["bend_angles"] = np.asarray(tel.bend_angles, dtype=np.float64)
    if tel.wire_mask is not None:
        out["wire_mask"] = np.asarray(tel.wire_mask, dtype=np.uint8)
    return out


def recording_meta(cfg: Config) -> dict:
    """What a replay needs to know about how the recording was made."""
    phantom = dataclasses.asdict(cfg.phantom)
    return {
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "phantom": {
            k: phantom[k] for k in ("name", "target", "mask_path", "outset_px", "targets_px")
        },
        "backend": cfg.backend.name,
        "obs": dataclasses.asdict(cfg.obs),
        "action": dataclasses.asdict(cfg.action),
        "reward": cfg.reward.name,
        "action_interval": cfg.env.action_interval,
        "calibration": cfg.backend.calibration_folder(),
        "config": OmegaConf.to_yaml(OmegaConf.structured(cfg)),
    }


class RecordingEnv:
    """A GuidewireEnv that writes every finished episode to a recording folder."""

    def __init__(self, env: Env, writer: RecordingWriter) -> None:
        self.env, self.writer = env, writer
        self._open = False
        self.write_seconds: list[float] = []  # per step, to show recording costs little

    def __getattr__(self, name: str):
        return getattr(self.env, name)

    def reset(self, seed: int | None = None) -> tuple[np.ndarray, dict]:
        if self._open:
            log.warning("episode %d reset before it ended: not kept", self.writer.next_index)
        obs, info = self.env.reset(seed=seed)
        self.writer.begin({"obs": obs, **telemetry_arrays(self.env.telemetry)})
        self._open = True
        return obs, info

    def step(self, action) -> StepResult:
        res = self.env.step(action)
        command = self.env.last_command
        t0 = time.perf_counter()
        tel = self.env.telemetry
        step = {
            "obs": res.observation,
            "action": np.asarray(action),
            "command": np.array([command.translation_speed, command.rotation_speed]),
            "reward": np.float64(res.reward),
            "terminated": res.terminated,
            "truncated": res.truncated,
            **{k: np.float64(v) for k, v in res.info.items() if k.startswith("reward_")},
            **telemetry_arrays(tel),
        }
        log_line = {
            "step": self.env.steps,
            "tip": [float(tel.tip[0]), float(tel.tip[1])],
            "force": float(tel.force),
            "action": np.asarray(action).tolist(),
        }
        self.writer.add(step, log_line)
        if res.terminated or res.truncated:
            self.writer.end()
            self._open = False
        self.write_seconds.append(time.perf_counter() - t0)
        return res

    def close(self) -> None:
        self.writer.close()
        self.env.close()


def record(cfg: Config, out: Path, policy: Policy, episodes: int, progress: bool = True) -> Path:
    """Run ``episodes`` episodes of ``policy`` (obs → action) and record them into ``out``."""
    writer = RecordingWriter(out, recording_meta(cfg))
    first = writer.next_index
    if first:  # appending: go on with the numbering and the seeds, never repeat an episode
        log.info(
            "%s already holds episodes 0-%d: recording episodes %d-%d with seeds %d-%d",
            out, first - 1, first, first + episodes - 1, cfg.seed + first,
            cfg.seed + first + episodes - 1,
        )  # fmt: skip
    env = RecordingEnv(make_env(cfg), writer)
    try:
        for ep in tqdm(range(episodes), desc="record", unit="ep", disable=not progress):
            obs, _ = env.reset(seed=cfg.seed + first + ep)
            start_episode(policy, env)
            while True:
                res = env.step(policy(obs))
                obs = res.observation
                if res.terminated or res.truncated:
                    break
    finally:
        env.close()
    w = np.asarray(env.write_seconds) * 1e3
    log.info(
        "recorded %d episodes -> %s (writing: median %.3f ms per step, %.1f ms at episode ends)",
        episodes, out, float(np.median(w)), float(np.max(w)),
    )  # fmt: skip
    return Path(out)
