"""Checkpoints: the learner's whole state, so `vasctk train resume=<run dir>` goes on exactly.

``checkpoints/`` in a run directory holds ``step_<N>.pt`` (periodic), ``last.pt`` (at the end,
at Ctrl-C, and at each periodic save) and ``best.pt`` (best by evaluation success, then
reward). ``last.pt`` comes with ``replay/``, the replay buffer's contents, which resuming
needs; periodic and best checkpoints hold the networks and optimisers only, to keep a
long run's directory small.
"""

from __future__ import annotations

import random
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from ..algos import Agent

FORMAT_VERSION = 1


class CheckpointError(RuntimeError):
    pass


@dataclass
class Progress:
    env_steps: int = 0
    updates: int = 0
    episodes: int = 0
    wall_time: float = 0.0
    best_score: tuple[float, float] = (-1.0, float("-inf"))


def _rng_state() -> dict:
    return {
        "torch": torch.get_rng_state(),
        "numpy": np.random.get_state(),
        "python": random.getstate(),
    }


def _set_rng_state(state: dict) -> None:
    torch.set_rng_state(state["torch"])
    np.random.set_state(state["numpy"])
    random.setstate(state["python"])


def save(path: Path, agent: Agent, progress: Progress, meta: dict) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    blob = {
        "format_version": FORMAT_VERSION,
        "meta": meta,
        "agent": agent.state_dict(),
        "progress": asdict(progress),
        "rng": _rng_state(),
    }
    tmp = path.with_suffix(".tmp")
    torch.save(blob, tmp)
    tmp.replace(path)  # never a half-written checkpoint under the real name
    return path


def read(path: Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"no checkpoint at {path}")
    try:
        blob = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as e:  # torch raises several types for a damaged file
        raise CheckpointError(f"checkpoint {path} cannot be read ({e}); it may be damaged") from e
    version = blob.get("format_version") if isinstance(blob, dict) else None
    if version != FORMAT_VERSION:
        raise CheckpointError(
            f"checkpoint {path} has format version {version}; "
            f"this vasctk reads version {FORMAT_VERSION}"
        )
    return blob


def check_compatible(blob: dict, meta: dict, path: Path) -> None:
    for key in ("algo", "obs_shape", "action_size"):
        if blob["meta"].get(key) != meta.get(key):
            raise CheckpointError(
                f"checkpoint {path} was written with {key}={blob['meta'].get(key)}, "
                f"this config has {key}={meta.get(key)}: resume with the run's own config"
            )


def restore(blob: dict, agent: Agent, restore_rng: bool = True) -> Progress:
    agent.load_state_dict(blob["agent"])
    p = blob["progress"]
    progress = Progress(**{**p, "best_score": tuple(p["best_score"])})
    if restore_rng:
        _set_rng_state(blob["rng"])
    return progress
