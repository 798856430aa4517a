"""Checkpoints: the learner's whole state, so `vasctk train resume=<run dir>` goes on exactly.

``checkpoints/`` in a run directory holds ``step_<N>.pt`` (periodic), ``last.pt`` (at the end,
at Ctrl-C, and at each periodic save) and ``best.pt`` (best by evaluation success, then
reward). ``last.pt`` comes with ``replay/``, the replay buffer's contents, which resuming
needs; periodic and best checkpoints hold the networks and optimisers only, to keep a
long run's directory small.

Nothing in a checkpoint runs code: it is read with ``torch.load(weights_only=True)``
(tensors, numbers, strings and containers of them; a file that needs anything else is
refused), its RNG states are stored as plain tensors, and the payload carries a SHA-256
digest that is checked before the payload is read, so a damaged file is refused, never used.
"""

from __future__ import annotations

import hashlib
import io
import pickle
import random
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from ..algos import Agent

FORMAT_VERSION = 2  # 2: a digest over a weights-only payload; 1: a bare pickle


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
    """Every generator's state as tensors and numbers: nothing a weights-only load refuses."""
    kind, keys, pos, has_gauss, cached = np.random.get_state(legacy=True)  # the MT19937 tuple
    assert not isinstance(keys, str)
    version, internal, gauss_next = random.getstate()
    return {
        "torch": torch.get_rng_state(),
        "numpy": {"kind": str(kind), "keys": torch.from_numpy(keys.astype(np.int64)),
                  "pos": int(pos), "has_gauss": int(has_gauss), "cached": float(cached)},
        "python": {"version": int(version), "internal": torch.tensor(internal, dtype=torch.int64),
                   "gauss_next": gauss_next},
    }  # fmt: skip


def _set_rng_state(state: dict) -> None:
    torch.set_rng_state(state["torch"])
    n, py = state["numpy"], state["python"]
    keys = n["keys"].numpy().astype(np.uint32)
    np.random.set_state((n["kind"], keys, n["pos"], n["has_gauss"], n["cached"]))
    random.setstate((py["version"], tuple(py["internal"].tolist()), py["gauss_next"]))


def save(path: Path, agent: Agent, progress: Progress, meta: dict, optimizers: bool = True) -> Path:
    """``agent`` and ``progress`` at ``path``; ``optimizers=False`` leaves the optimisers'
    state out (a policy to evaluate, under half the size; it cannot be resumed)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = io.BytesIO()
    state = agent.state_dict()
    if not optimizers:
        state["optimizers"] = {}
    torch.save(
        {
            "meta": meta,
            "agent": state,
            "progress": asdict(progress),
            "rng": _rng_state(),
        },
        payload,
    )
    data = payload.getvalue()
    blob = {
        "format_version": FORMAT_VERSION,
        "sha256": hashlib.sha256(data).hexdigest(),
        "payload": torch.frombuffer(bytearray(data), dtype=torch.uint8),
    }
    tmp = path.with_suffix(".tmp")
    torch.save(blob, tmp)
    tmp.replace(path)  # never a half-written checkpoint under the real name
    return path


def read(path: Path) -> dict:
    """The checkpoint at ``path``: its digest verified, nothing in it run."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"no checkpoint at {path}")
    blob = _load(path, path)
    version = blob.get("format_version") if isinstance(blob, dict) else None
    if version != FORMAT_VERSION:
        raise CheckpointError(
            f"checkpoint {path} has format version {version}; this vasctk reads version "
            f"{FORMAT_VERSION} (checkpoints written before it pickled Python objects, which "
            "it no longer loads: retrain, or load it with the vasctk that wrote it)"
        )
    payload = blob.get("payload")
    if not isinstance(payload, torch.Tensor) or payload.dtype != torch.uint8:
        raise CheckpointError(f"checkpoint {path} holds no payload; it is damaged")
    data = payload.numpy().tobytes()
    if hashlib.sha256(data).hexdigest() != blob.get("sha256"):
        raise CheckpointError(
            f"checkpoint {path} does not match its SHA-256 digest: it is damaged (a partial "
            "copy or changed bytes); use another checkpoint of the run or retrain"
        )
    inner = _load(io.BytesIO(data), path)
    missing = [k for k in ("meta", "agent", "progress", "rng") if k not in inner]
    if missing:
        raise CheckpointError(f"checkpoint {path} lacks {', '.join(missing)}; it is damaged")
    return inner


def _load(source: Path | io.BytesIO, path: Path) -> dict:
    try:
        return torch.load(source, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as e:  # what a weights-only load says of code in a file
        raise CheckpointError(
            f"checkpoint {path} holds Python objects beyond tensors and numbers, which could "
            "run code when loaded, so it is refused (checkpoints of vasctk before format 2 "
            "hold numpy objects: retrain, or read it with the vasctk that wrote it)"
        ) from e
    except Exception as e:  # torch raises several types for a damaged file
        raise CheckpointError(f"checkpoint {path} cannot be read ({e}); it may be damaged") from e


def check_compatible(blob: dict, meta: dict, path: Path) -> None:
    for key in ("algo", "obs_shape", "action_size"):
        if blob["meta"].get(key) != meta.get(key):
            raise CheckpointError(
                f"checkpoint {path} was written with {key}={blob['meta'].get(key)}, "
                f"this config has {key}={meta.get(key)}: resume with the run's own config"
            )


def progress_of(blob: dict) -> Progress:
    """The training progress a checkpoint records."""
    p = blob["progress"]
    return Progress(**{**p, "best_score": tuple(p["best_score"])})


def restore(blob: dict, agent: Agent, restore_rng: bool = True) -> Progress:
    agent.load_state_dict(blob["agent"])
    if restore_rng:
        _set_rng_state(blob["rng"])
    return progress_of(blob)


def folder_digests(folder: Path) -> dict[str, str]:
    """SHA-256 of every file under ``folder``, by path relative to it (a saved replay
    buffer's, kept in ``last.pt`` and checked on resume)."""
    out = {}
    for f in sorted(p for p in Path(folder).rglob("*") if p.is_file()):
        h = hashlib.sha256()
        with open(f, "rb") as stream:
            for chunk in iter(lambda: stream.read(1 << 20), b""):
                h.update(chunk)
        out[str(f.relative_to(folder))] = h.hexdigest()
    return out
