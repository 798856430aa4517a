"""The speed table of the README and ``docs/guide/benchmarks.md``, generated from the newest
published benchmark file (``docs/benchmarks/``): one row per measure, the machine and
commit named above it. ``make results`` rewrites both between their ``bench-table``
markers; a test fails when either differs from what this module produces.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .record import PUBLISHED, BenchFileError, latest, read

BEGIN, END = "<!-- bench-table: begin -->", "<!-- bench-table: end -->"


def _number(key: str, digits: int = 0) -> Callable[[dict[str, Any]], str | None]:
    def value(values: dict[str, Any]) -> str | None:
        x = values.get(key)
        return None if x is None else f"{x:.{digits}f}"

    return value


def _pair(first: str, second: str, digits: int = 0) -> Callable[[dict[str, Any]], str | None]:
    one, two = _number(first, digits), _number(second, digits)

    def value(values: dict[str, Any]) -> str | None:
        a, b = one(values), two(values)
        return None if a is None or b is None else f"{a} / {b}"

    return value


def _reached(*prefixes: str) -> Callable[[dict[str, Any]], str | None]:
    """Per prefix, the sum of the ``"k/n"`` counts of every key starting with it, joined
    by " · " (a prefix without keys is left out)."""

    def one(values: dict[str, Any], prefix: str) -> str | None:
        counts = [v for k, v in values.items() if k.startswith(prefix) and isinstance(v, str)]
        if not counts:
            return None
        got = sum(int(c.split("/")[0]) for c in counts)
        of = sum(int(c.split("/")[1]) for c in counts)
        return f"{got} / {of} ({100 * got / of:.0f} %)"

    def value(values: dict[str, Any]) -> str | None:
        found = [r for r in (one(values, p) for p in prefixes) if r is not None]
        return " · ".join(found) or None

    return value


@dataclass(frozen=True)
class Measure:
    section: str
    label: str
    value: Callable[[dict[str, Any]], str | None]
    goal: str = ""


MEASURES: tuple[Measure, ...] = (
    Measure("env", "env steps/s, PyBullet, 64 px image / path features",
            _pair("env_steps_per_s_image", "env_steps_per_s_state"), "≥ 200"),
    Measure("env", "env steps/s, MuJoCo, 64 px image / path features",
            _pair("env_steps_per_s_image_mujoco", "env_steps_per_s_state_mujoco"), "≥ 200"),
    Measure("env", "the expert's steps/s on fig1, PyBullet / MuJoCo",
            _pair("expert_steps_per_s_image", "expert_steps_per_s_image_mujoco")),
    Measure("env", "env steps/s, PyBullet's angled wire (`backend/wire=angled`)",
            _number("env_steps_per_s_image_angled_wire")),
    Measure("env", "MuJoCo vector env, 1 / 2 worker processes, steps/s",
            _pair("vector_env_steps_per_s_image_mujoco_1_worker",
                  "vector_env_steps_per_s_image_mujoco_2_workers")),
    Measure("env", "render one observation, ms", _number("render_observation_ms", 3), "< 0.2"),
    Measure("env", "recording: write per step / at an episode's end, ms",
            _pair("record_write_ms_per_step_median", "record_write_ms_episode_end_median", 2)),
    Measure("learning", "DSAC-AE update at Table I (140 px, batch 512), fp32, updates/s",
            _number("precision_table1_140px_b512_fp32_updates_per_s", 2)),
    Measure("learning", "the same update against its FLOP floor (fp32 matrix rate)",
            _number("precision_table1_140px_b512_fp32_floor_ratio", 2), "≥ 0.5"),
    Measure("learning", "DSAC-AE update, `budget=cpu` (64 px) / `quickstart` (48 px), updates/s",
            _pair("learner_budget_cpu_64px_b64_updates_per_s",
                  "learner_quickstart_48px_b64_updates_per_s", 1)),
    Measure("learning", "TorchRL's buffer path ÷ bare tensors, Table I update",
            _number("learner_table1_140px_b512_overhead_ratio", 2), "≤ 1.1"),
    Measure("learning", "actor p50, 140 px, 1 thread, ONNX Runtime / torch, ms",
            _pair("actor_latency_onnxruntime_p50_ms", "actor_latency_torch_p50_ms", 2)),
    Measure("learning", "collection alone (`quickstart`), ONNX Runtime / torch actor, steps/s",
            _pair("train_collect_steps_per_s", "train_collect_steps_per_s_torch_actor")),
    Measure("learning", "async ÷ sync, steady state",
            _number("train_speedup_steady", 2), "≥ 1.6"),
    Measure("robot", "serial STATUS round trip over a pty, p50 / p99, ms",
            _pair("serial STATUS round trip ms (p50)", "serial STATUS round trip ms (p99)", 2)),
    Measure("robot", "camera pipeline, 480 × 480 px: wire mask / tip, p50, ms",
            _pair("camera pipeline: mask ms (p50)", "camera pipeline: tip ms (p50)", 1)),
    Measure("robot", "camera: first frame after a request, p50, ms",
            _number("first frame after a request ms (p50)", 0)),
    Measure("reach", "the expert reaches the anatomy sets' first 24 (anatomy, target) pairs, "
            "MuJoCo / PyBullet angled / default",
            _reached("mujoco: anatomy sets:", "angled wire: anatomy sets:", "anatomy sets:"),
            "≥ 95 %"),
    Measure("reach", "the expert reaches the drawn plates, MuJoCo / PyBullet angled / default",
            _reached("mujoco: drawn:", "angled wire: drawn:", "drawn:")),
    Measure("reach", "sharp-corner masks: mm beyond the lumen, random actions / expert, MuJoCo",
            _pair("mujoco: sharp-corner masks: mm beyond the lumen, random actions",
                  "mujoco: sharp-corner masks: mm beyond the lumen, expert", 2), "≤ 0.2"),
    Measure("reach", "the same, PyBullet's default wire",
            _pair("sharp-corner masks: mm beyond the lumen, random actions",
                  "sharp-corner masks: mm beyond the lumen, expert", 2), "≤ 0.2"),
)  # fmt: skip


def _machine_line(section: dict[str, Any]) -> str:
    m = section["machine"]
    cores = f"{m.get('logical_cores')} logical cores"
    if m.get("physical_cores"):
        cores += f" ({m['physical_cores']} physical)"
    isa = m.get("torch_cpu_capability") or "?"
    memory = f", {m['memory_gb']:.0f} GB" if m.get("memory_gb") else ""
    return f"{m.get('cpu') or 'an unnamed CPU'}, {cores}, torch's {isa} kernels{memory}"


def table(bench: Path) -> str:
    """The speed table of ``bench``: a row per measure it holds, with its goal."""
    sections = read(bench)
    by_run: dict[tuple[str, str], list[str]] = {}
    for name, s in sections.items():
        by_run.setdefault((_machine_line(s), f"{s['date'][:10]}, commit {s['commit'][:7]}"),
                          []).append(name)  # fmt: skip
    shown = f"{PUBLISHED.as_posix()}/{bench.name}"
    lines = [f"Measured by `make bench` (`{shown}`), medians of one run each:", ""]
    for (machine, when), names in by_run.items():
        lines.append(f"- {', '.join(sorted(names))}: {machine}; {when}")
    lines += ["", "| measure | value | goal |", "|---|---|---|"]
    for m in MEASURES:
        if m.section not in sections:
            continue
        value = m.value(sections[m.section]["values"])
        if value is not None:
            lines.append(f"| {m.label} | {value} | {m.goal} |")
    return "\n".join(lines) + "\n"


def with_table(text: str, bench: Path, where: str) -> str:
    """``text`` with what is between its bench-table markers replaced by the table."""
    if BEGIN not in text or END not in text:
        raise BenchFileError(f"{where} has no {BEGIN} … {END} markers around its speed table")
    before, rest = text.split(BEGIN, 1)
    return f"{before}{BEGIN}\n{table(bench)}{END}{rest.split(END, 1)[1]}"


def write_tables(pages: list[Path], published: Path = PUBLISHED) -> Path:
    """Rewrite the speed table in each of ``pages`` from the newest published file."""
    bench = latest(published)
    for page in pages:
        page.write_text(with_table(page.read_text(), bench, str(page)))
    return bench
