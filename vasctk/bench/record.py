"""What a benchmark file holds: each section's values with the machine and the commit they
were measured on.

``make bench`` writes ``outputs/bench.json``::

    {"format": 2,
     "sections": {"env": {"date": "2026-12-24T01:02:03+00:00",
                          "commit": "9e6068e…", "dirty": false,
                          "machine": {"cpu": "AMD EPYC 7B13", "logical_cores": 2, …},
                          "values": {"env_steps_per_s_image": 206.4, …}}, …}}

A run of some sections replaces those sections and keeps the others, each with its own
machine and commit, so a file never mixes numbers of two runs under one label.
``python -m vasctk.bench publish`` copies it under ``docs/benchmarks/`` with the date and
commit in its name; the README's speed table is generated from the newest file there.
"""

from __future__ import annotations

import datetime as dt
import json
import os
import platform
import shutil
import subprocess
from pathlib import Path
from typing import Any

FORMAT = 2
PUBLISHED = Path("docs/benchmarks")


class BenchFileError(ValueError):
    """A benchmark file that is not one ``make bench`` writes."""


def _cpuinfo() -> dict[str, Any]:
    """Model, flags and core counts from ``/proc/cpuinfo`` (Linux); empty elsewhere."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:
        return {}
    model, flags, cores = "", list[str](), set[tuple[str, str]]()
    physical = core = ""
    for line in text.splitlines():
        key, _, value = line.partition(":")
        key, value = key.strip(), value.strip()
        if key == "model name" and not model:
            model = value
        elif key in ("flags", "Features") and not flags:
            flags = sorted(value.split())
        elif key == "physical id":
            physical = value
        elif key == "core id":
            core = value
            cores.add((physical, core))
    return {"cpu": model, "flags": flags, "physical_cores": len(cores) or None}


def _memory_gb() -> float | None:
    try:
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal:"):
                return round(int(line.split()[1]) / 2**20, 1)
    except OSError:
        pass
    return None


def machine() -> dict[str, Any]:
    """The machine a measurement ran on: CPU model, its instruction-set flags, cores,
    memory, and the versions that set the speed (Python, torch and the vector ISA torch
    picked)."""
    import torch

    info = _cpuinfo()
    return {
        "cpu": info.get("cpu") or platform.processor() or platform.machine(),
        "logical_cores": os.cpu_count(),
        "physical_cores": info.get("physical_cores"),
        "memory_gb": _memory_gb(),
        "torch_cpu_capability": torch.backends.cpu.get_cpu_capability(),
        "flags": info.get("flags", []),
        "os": platform.platform(),
        "python": platform.python_version(),
        "torch": torch.__version__,
    }


def commit(repo: Path | None = None) -> tuple[str, bool]:
    """The checked-out commit and whether tracked files differ from it (``("unknown",
    False)`` outside a git checkout)."""
    where = str(repo or Path(__file__).resolve().parents[2])
    git = shutil.which("git")
    if git is None:
        return "unknown", False
    try:
        sha = subprocess.run(
            [git, "-C", where, "rev-parse", "HEAD"], capture_output=True, text=True, check=True
        ).stdout.strip()
        status = subprocess.run(
            [git, "-C", where, "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout
    except (subprocess.CalledProcessError, OSError):
        return "unknown", False
    return sha, bool(status.strip())


def read(path: Path) -> dict[str, dict[str, Any]]:
    """The sections of a benchmark file, each with ``date``, ``commit``, ``dirty``,
    ``machine`` and ``values``."""
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise BenchFileError(f"{path}: not a readable benchmark file ({e})") from e
    if not isinstance(data, dict) or data.get("format") != FORMAT:
        raise BenchFileError(
            f"{path}: written by an older `make bench` (no machine or commit with its "
            f"numbers); rerun `make bench` to write one in format {FORMAT}"
        )
    sections = data.get("sections")
    if not isinstance(sections, dict):
        raise BenchFileError(f"{path}: has no 'sections'")
    for name, section in sections.items():
        missing = {"date", "commit", "machine", "values"} - set(section)
        if missing:
            raise BenchFileError(f"{path}: section {name!r} lacks {sorted(missing)}")
    return sections


def write(results: dict[str, dict[str, Any]], out: Path) -> dict[str, dict[str, Any]]:
    """Add the sections just measured to ``out`` (replacing those of the same name) with
    this machine and commit; the file's other sections keep their own. A file in the old
    flat format is set aside as ``<name>.old.json`` rather than mixed in."""
    out = Path(out)
    sections: dict[str, dict[str, Any]] = {}
    if out.exists():
        try:
            sections = read(out)
        except BenchFileError:
            out.replace(out.with_suffix(".old.json"))
    sha, dirty = commit()
    stamp = {
        "date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"),
        "commit": sha,
        "dirty": dirty,
        "machine": machine(),
    }
    for name, values in results.items():
        sections[name] = {**stamp, "values": values}
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp")
    tmp.write_text(json.dumps({"format": FORMAT, "sections": sections}, indent=2) + "\n")
    tmp.replace(out)
    return sections


def publish(source: Path, into: Path = PUBLISHED) -> Path:
    """Copy a benchmark file under ``into`` as ``<date>-<commit>.json`` (its newest
    section's date and commit), refusing one measured on uncommitted changes."""
    sections = read(source)
    newest = max(sections.values(), key=lambda s: s["date"])
    dirty = sorted(name for name, s in sections.items() if s.get("dirty"))
    if dirty:
        raise BenchFileError(
            f"{source}: sections {dirty} were measured with uncommitted changes; commit, "
            "rerun `make bench` for them, then publish"
        )
    name = f"{newest['date'][:10]}-{newest['commit'][:7]}.json"
    into.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(source, into / name)
    return into / name


def latest(into: Path = PUBLISHED) -> Path:
    """The published benchmark file with the newest measurement in it."""
    files = sorted(Path(into).glob("*.json"))
    if not files:
        raise BenchFileError(f"no benchmark file under {into}: run `make bench`, then publish")
    return max(files, key=lambda f: max(s["date"] for s in read(f).values()))
