"""The on-disk recording format, version 1: one folder per recording.

::

    <recording>/
      meta.json             format version, phantom reference, backend, obs/action config,
                            calibration (if any), the composed config, creation time
      phantom.png           the vessel mask, when the phantom came from a mask file
      index.jsonl           one line per finished episode: file, steps, bytes, sha256
      ep_000000.npz         one compressed file per finished episode (arrays below)
      ep_000001.partial     a step log of the episode being recorded (removed when it ends)

Why a folder of per-episode files: each episode is written to a temporary name, flushed and
renamed only when it ends, and only then listed in ``index.jsonl``; a crash or power loss
can only lose the episode in progress, and every listed episode carries a checksum. Binary
masks compress well in ``npz``; telemetry is kept in float64 so a replay re-renders
observations bit for bit. The ``.partial`` step log (one JSON line per step: tip, force,
action) says how far an interrupted episode got.

Arrays of an episode with T steps (index 0 is the state after reset):
``obs`` (T+1, …), ``action`` (T, …), ``command`` (T, 2: mm/s, rad/s), ``reward`` (T,),
``reward_<term>`` (T,), ``terminated``/``truncated`` (T,), and telemetry ``tip``,
``tip_direction`` (T+1, 2), ``wire_points`` (T+1, n, 2), ``force``, ``insertion``,
``rotation``, ``time`` (T+1,), ``bend_angles`` (T+1, k) when the backend has them, and
``frames`` (T+1, H, W, 3) raw camera frames when it has a camera.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

FORMAT_VERSION = 1
TELEMETRY = ("tip", "tip_direction", "wire_points", "force", "insertion", "rotation", "time")


class RecordingError(RuntimeError):
    pass


def _fsync_write(path: Path, data: bytes) -> None:
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    tmp.replace(path)


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _arrays(data: bytes) -> dict[str, np.ndarray]:
    """An episode file's arrays; ValueError for one that is not plain data (never
    unpickled)."""
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        return {name: z[name] for name in z.files}


class RecordingWriter:
    """Appends episodes to a recording folder (new, or an existing one of the same kind)."""

    def __init__(self, path: Path, meta: dict) -> None:
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=True)
        meta_file = self.path / "meta.json"
        if meta_file.exists():
            old = read_meta(self.path)
            for key in ("phantom", "obs", "action"):
                if old.get(key) != meta.get(key):
                    raise RecordingError(
                        f"{self.path} holds a recording with {key}={old.get(key)}; this one has "
                        f"{key}={meta.get(key)}: record into a new folder"
                    )
        else:
            _fsync_write(
                meta_file, json.dumps({"format_version": FORMAT_VERSION, **meta}, indent=2).encode()
            )
        # Continue after every episode already there, listed or interrupted: a crashed
        # episode's step log stays as it was (reported by `record check`), never appended to
        listed = [int(e.get("episode", i)) for i, e in enumerate(read_index(self.path))]
        partial = [int(p.name[3:9]) for p in self.path.glob("ep_??????.partial")]
        self.next_index = max([*listed, *partial], default=-1) + 1
        self._steps: list[dict] | None = None
        self._partial: io.TextIOWrapper | None = None

    # one episode ------------------------------------------------------------------

    def begin(self, first: dict) -> None:
        """Start an episode with the state after reset (obs and telemetry arrays)."""
        self._steps = [first]
        self._partial = open(self.path / f"ep_{self.next_index:06d}.partial", "a")  # noqa: SIM115

    def add(self, step: dict, log: dict) -> None:
        """One step: arrays for the episode file, and a small JSON record for the step log."""
        if self._steps is None:
            raise RecordingError("add() before begin()")
        self._steps.append(step)
        assert self._partial is not None  # begin() opened it
        self._partial.write(json.dumps(log) + "\n")
        self._partial.flush()

    def end(self) -> Path:
        """Write the finished episode; returns its file."""
        steps, self._steps = self._steps, None
        if steps is None or self._partial is None:
            raise RecordingError("end() before begin()")
        arrays: dict[str, np.ndarray] = {}
        keys = {k for s in steps for k in s}
        for k in sorted(keys):
            vals = [s[k] for s in steps if k in s]
            arrays[k] = np.asarray(vals)
        buf = io.BytesIO()
        np.savez_compressed(buf, **arrays)  # type: ignore[arg-type]  # stubs: allow_pickle=
        data = buf.getvalue()
        name = f"ep_{self.next_index:06d}.npz"
        _fsync_write(self.path / name, data)
        entry = {
            "episode": self.next_index,
            "file": name,
            "steps": len(steps) - 1,
            "bytes": len(data),
            "sha256": _sha256(data),
        }
        with open(self.path / "index.jsonl", "a") as f:
            f.write(json.dumps(entry) + "\n")
            f.flush()
            os.fsync(f.fileno())
        self._partial.close()
        (self.path / f"ep_{self.next_index:06d}.partial").unlink(missing_ok=True)
        self.next_index += 1
        return self.path / name

    def close(self) -> None:
        if self._partial is not None and not self._partial.closed:
            self._partial.close()


def read_meta(path: Path) -> dict:
    path = Path(path)
    f = path / "meta.json"
    if not path.exists():
        raise RecordingError(f"recording {path} does not exist")
    if not f.is_file():
        raise RecordingError(f"{path} is not a vasctk recording: it has no meta.json")
    try:
        meta = json.loads(f.read_text())
    except json.JSONDecodeError as e:
        raise RecordingError(f"{f} is damaged: {e}") from e
    version = meta.get("format_version")
    if version != FORMAT_VERSION:
        raise RecordingError(
            f"{f} has format version {version}; this vasctk reads version {FORMAT_VERSION}"
        )
    return meta


INDEX_KEYS = ("file", "steps", "bytes", "sha256")


def read_index(path: Path, torn: list[int] | None = None) -> list[dict]:
    """The listed episodes. A last line torn by a crash while appending was never listed:
    skipped (its number appended to ``torn``); a damaged line before it is an error."""
    f = Path(path) / "index.jsonl"
    if not f.is_file():
        return []
    lines = f.read_text().splitlines()
    out = []
    for n, line in enumerate(lines, 1):
        if not line.strip():
            continue
        try:
            entry = json.loads(line)
            if not isinstance(entry, dict) or not all(k in entry for k in INDEX_KEYS):
                raise ValueError("not an episode entry")
        except (json.JSONDecodeError, ValueError):
            if n == len(lines):
                if torn is not None:
                    torn.append(n)
                break
            raise RecordingError(
                f"{f} line {n} is damaged; remove the line (its episode is lost) or record anew"
            ) from None
        out.append(entry)
    return out


@dataclass
class Episode:
    index: int
    file: Path
    arrays: dict[str, np.ndarray]

    @property
    def steps(self) -> int:
        return len(self.arrays["reward"])


def episode_problems(ep: Episode) -> list[str]:
    """What makes an episode unreplayable although its checksum matches: missing arrays, or
    arrays whose lengths disagree (T steps: T actions and rewards, T+1 states)."""
    missing = {"obs", "action", "reward", "terminated", "command", *TELEMETRY} - set(ep.arrays)
    if missing:
        return [f"{ep.file.name} lacks {sorted(missing)}"]
    steps = len(ep.arrays["reward"])
    rewards = [k for k in ep.arrays if k.startswith("reward")]
    per_step = ("action", "command", "terminated", *rewards)
    wrong = [k for k in per_step if len(ep.arrays[k]) != steps]
    wrong += [k for k in ("obs", *TELEMETRY) if len(ep.arrays[k]) != steps + 1]
    if wrong:
        lengths = ", ".join(f"{k} {len(ep.arrays[k])}" for k in sorted(wrong))
        return [
            f"{ep.file.name}: {steps} steps but {lengths} (want {steps} per step, "
            f"{steps + 1} per state)"
        ]
    return []


class Recording:
    """Read access to a recording folder; every episode is checked against its checksum."""

    def __init__(self, path: Path) -> None:
        self.path = Path(path)
        self.meta = read_meta(self.path)
        self.torn_index_lines: list[int] = []
        self.index = read_index(self.path, self.torn_index_lines)

    def __len__(self) -> int:
        return len(self.index)

    def partial_episodes(self) -> list[tuple[str, int]]:
        """Interrupted episodes: (file, steps logged)."""
        out = []
        for p in sorted(self.path.glob("ep_*.partial")):
            out.append((p.name, sum(1 for line in p.read_text().splitlines() if line.strip())))
        return out

    def _verified_bytes(self, k: int) -> tuple[Path, bytes]:
        """Episode ``k``'s file and bytes, after its size and checksum match the index."""
        if not 0 <= k < len(self.index):
            raise RecordingError(f"{self.path} has {len(self.index)} episodes; no episode {k}")
        entry = self.index[k]
        f = self.path / entry["file"]
        if not f.is_file():
            raise RecordingError(f"episode {k}: {f} is missing")
        data = f.read_bytes()
        if len(data) != entry["bytes"]:
            raise RecordingError(
                f"episode {k}: {f} is truncated ({len(data)} of {entry['bytes']} bytes)"
            )
        if _sha256(data) != entry["sha256"]:
            raise RecordingError(f"episode {k}: {f} is corrupted (checksum mismatch)")
        return f, data

    def episode(self, k: int) -> Episode:
        f, data = self._verified_bytes(k)
        try:
            arrays = _arrays(data)
        except ValueError as e:  # an object array: loading it would unpickle
            raise RecordingError(
                f"episode {k}: {f} holds an array that is not plain data ({e}); it is not "
                "read (reading it would run code): record the episode anew"
            ) from None
        return Episode(k, f, arrays)

    def intact(self) -> list[int]:
        """The listed episodes whose files are there with their recorded size and checksum:
        the ones a replay serves (read, not decompressed: a replay loads each when it
        starts it, and skips one whose arrays then disagree)."""
        out = []
        for k in range(len(self.index)):
            try:
                self._verified_bytes(k)
            except (RecordingError, OSError):
                continue
            out.append(k)
        return out

    def unlisted_files(self) -> list[Path]:
        """Episode files the index does not list (an index deleted, emptied or cut short)."""
        listed = {e["file"] for e in self.index}
        return [p for p in sorted(self.path.glob("ep_??????.npz")) if p.name not in listed]

    def check(self) -> list[str]:
        """Problems found, one line each (empty: every episode is intact)."""
        problems = []
        unlisted = self.unlisted_files()
        repair = (
            f"`vasctk record repair {self.path}` rebuilds the index from the episodes that verify"
        )
        if not (self.path / "index.jsonl").is_file():
            problems.append(
                f"{self.path} has no index.jsonl: " + (
                    f"{len(unlisted)} episode files are there unlisted; {repair}" if unlisted
                    else "no episode was ever finished"
                )
            )  # fmt: skip
        elif not self.index:
            problems.append(
                f"{self.path}/index.jsonl lists no episode"
                + (f", but {len(unlisted)} episode files are there; {repair}" if unlisted else "")
            )
        elif unlisted:
            problems.append(
                f"{len(unlisted)} episode files are not in index.jsonl "
                f"({', '.join(p.name for p in unlisted[:5])}); {repair}"
            )
        for n in self.torn_index_lines:
            problems.append(
                f"index.jsonl line {n} is torn (a crash while appending): its episode is not "
                "listed and not replayed"
            )
        for k in range(len(self.index)):
            try:
                problems += [f"episode {k}: {p}" for p in episode_problems(self.episode(k))]
            except RecordingError as e:
                problems.append(str(e))
        for name, n in self.partial_episodes():
            problems.append(f"{name}: interrupted episode ({n} steps logged, not replayable)")
        for tmp in sorted(self.path.glob("*.tmp")):
            problems.append(f"{tmp.name}: a file left half-written by a crash (safe to delete)")
        return problems

    def repair(self) -> dict:
        """Rebuild ``index.jsonl`` from the episode files that load and whose arrays agree,
        in episode order; the old index is kept as ``index.jsonl.bak``. Returns counts."""
        entries, rejected = [], []
        for f in sorted(self.path.glob("ep_??????.npz")):
            data = f.read_bytes()
            try:
                arrays = _arrays(data)
                problems = episode_problems(Episode(int(f.name[3:9]), f, arrays))
            except (OSError, ValueError, EOFError) as e:  # not a readable npz
                problems = [f"{f.name} does not load ({type(e).__name__})"]
            if problems:
                rejected.append(problems[0])
                continue
            entries.append({"episode": int(f.name[3:9]), "file": f.name,
                            "steps": len(arrays["reward"]), "bytes": len(data),
                            "sha256": _sha256(data)})  # fmt: skip
        index = self.path / "index.jsonl"
        if index.is_file():
            index.replace(self.path / "index.jsonl.bak")
        _fsync_write(index, "".join(json.dumps(e) + "\n" for e in entries).encode())
        self.index = read_index(self.path)
        return {"listed": len(entries), "rejected": rejected}

    def info(self) -> dict:
        sizes = sum(e["bytes"] for e in self.index)
        return {
            "path": str(self.path),
            "format_version": self.meta["format_version"],
            "phantom": self.meta.get("phantom", {}).get("name"),
            "backend": self.meta.get("backend"),
            "obs": self.meta.get("obs", {}).get("kind"),
            "action": self.meta.get("action", {}).get("kind"),
            "episodes": len(self.index),
            "steps": sum(e["steps"] for e in self.index),
            "bytes": sizes,
            "interrupted_episodes": len(self.partial_episodes()),
        }
