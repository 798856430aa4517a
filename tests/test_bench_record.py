"""A benchmark file carries the machine and the commit of its numbers, and the speed tables
are generated from it."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from vasctk.bench.record import BenchFileError, latest, publish, read, write
from vasctk.bench.table import BEGIN, END, table, with_table

from .conftest import slow

ROOT = Path(__file__).resolve().parents[1]


def test_make_bench_writes_the_machine_and_the_commit_beside_its_numbers(tmp_path):
    """A real section (`robot`: the emulator on a pty, the camera pipeline) run as `make
    bench` runs it, in a fresh working directory."""
    res = subprocess.run(
        [sys.executable, "-m", "vasctk.bench", "robot"],
        cwd=tmp_path, capture_output=True, text=True, timeout=slow(120),
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-2000:]
    sections = read(tmp_path / "outputs" / "bench.json")
    robot = sections["robot"]
    assert robot["values"]["serial STATUS round trip ms (p50)"] > 0
    head = subprocess.run(
        ["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    assert robot["commit"] == head and isinstance(robot["dirty"], bool)
    m = robot["machine"]
    assert m["logical_cores"] == os.cpu_count()
    assert m["cpu"] and m["torch"].startswith("2.") and m["torch_cpu_capability"]
    if Path("/proc/cpuinfo").exists():
        assert m["physical_cores"] >= 1 and ("fpu" in m["flags"] or "fp" in m["flags"])


def test_a_section_run_replaces_its_own_and_keeps_the_others(tmp_path):
    out = tmp_path / "bench.json"
    write({"env": {"env_steps_per_s_image": 100.0}}, out)
    first = read(out)["env"]
    write({"robot": {"serial STATUS round trip ms (p50)": 0.5}}, out)
    both = read(out)
    assert both["env"] == first and set(both) == {"env", "robot"}
    write({"env": {"env_steps_per_s_image": 200.0}}, out)
    assert read(out)["env"]["values"]["env_steps_per_s_image"] == 200.0


def test_a_file_without_machine_or_commit_is_refused_and_set_aside(tmp_path):
    out = tmp_path / "bench.json"
    out.write_text(json.dumps({"env": {"env_steps_per_s_image": 206.4}}))
    with pytest.raises(BenchFileError, match=r"older `make bench`.*rerun `make bench`"):
        read(out)
    write({"robot": {"x": 1.0}}, out)  # the old numbers are kept aside, never mixed in
    assert set(read(out)) == {"robot"}
    assert json.loads((tmp_path / "bench.old.json").read_text())["env"]
    out.write_text("{not json")
    with pytest.raises(BenchFileError, match="not a readable benchmark file"):
        read(out)


def _section(date: str, sha: str, dirty: bool, values: dict) -> dict:
    machine = {"cpu": "Test CPU 9000", "logical_cores": 4, "physical_cores": 2,
               "memory_gb": 16.0, "torch_cpu_capability": "AVX2", "flags": ["avx2"]}  # fmt: skip
    return {"date": date, "commit": sha, "dirty": dirty, "machine": machine, "values": values}


def test_publish_names_the_file_by_date_and_commit_and_refuses_uncommitted_numbers(tmp_path):
    source = tmp_path / "bench.json"
    values = {"env_steps_per_s_image": 210.0, "env_steps_per_s_state": 180.5}
    sections = {"env": _section("2026-12-24T01:00:00+00:00", "a" * 40, True, values)}
    source.write_text(json.dumps({"format": 2, "sections": sections}))
    with pytest.raises(BenchFileError, match=r"\['env'\].*uncommitted"):
        publish(source, tmp_path / "published")
    sections["env"]["dirty"] = False
    source.write_text(json.dumps({"format": 2, "sections": sections}))
    first = publish(source, tmp_path / "published")
    assert first.name == "2026-12-24-aaaaaaa.json"
    sections["env"] = _section("2026-12-25T01:00:00+00:00", "b" * 40, False, values)
    source.write_text(json.dumps({"format": 2, "sections": sections}))
    assert latest(tmp_path / "published") == first
    newer = publish(source, tmp_path / "published")
    assert latest(tmp_path / "published") == newer != first
    assert first.exists()  # the older file stays as data


def test_the_speed_table_names_the_machine_and_shows_a_row_per_measure_held(tmp_path):
    bench = tmp_path / "2026-12-24-aaaaaaa.json"
    env = {"env_steps_per_s_image": 210.4, "env_steps_per_s_state": 180.5}
    reach = {"mujoco: anatomy sets: pairs": "9/10", "mujoco: drawn: arch": "3/4",
             "mujoco: drawn: hairpin": "4/4", "drawn: arch": "1/4"}  # fmt: skip
    sections = {
        "env": _section("2026-12-24T01:00:00+00:00", "a" * 40, False, env),
        "reach": _section("2026-12-23T01:00:00+00:00", "c" * 40, False, reach),
    }
    bench.write_text(json.dumps({"format": 2, "sections": sections}))
    text = table(bench)
    assert "Test CPU 9000, 4 logical cores (2 physical), torch's AVX2 kernels, 16 GB" in text
    assert "2026-12-24, commit aaaaaaa" in text and "2026-12-23, commit ccccccc" in text
    assert "| env steps/s, PyBullet, 64 px image / path features | 210 / 180 | ≥ 200 |" in text
    assert "| 9 / 10 (90 %) | ≥ 95 % |" in text  # the anatomy sets, MuJoCo alone
    assert "7 / 8 (88 %) · 1 / 4 (25 %)" in text
    assert "MuJoCo, 64 px" not in text  # a measure the file does not hold is left out
    assert "updates/s" not in text  # nor a section it does not hold
    page = f"# Speed\n\n{BEGIN}\nold rows\n{END}\n\nafter\n"
    rebuilt = with_table(page, bench, "page.md")
    assert "old rows" not in rebuilt and rebuilt.endswith(f"{END}\n\nafter\n")
    assert with_table(rebuilt, bench, "page.md") == rebuilt
    with pytest.raises(BenchFileError, match=r"page\.md has no .*markers"):
        with_table("# no table here\n", bench, "page.md")


def test_make_bench_without_a_section_measures_every_one_and_refuses_unknown_words():
    from vasctk.bench.__main__ import SECTIONS, parse

    assert parse([]) == list(SECTIONS) and parse(["env", "robot"]) == ["env", "robot"]
    assert parse(["publish"]) == ["publish"]
    for bad in (["envv"], ["publish", "env"]):
        with pytest.raises(SystemExit):
            parse(bad)
