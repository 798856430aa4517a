"""The documentation site builds with warnings as errors, and its gallery is complete."""

import os
import re
import subprocess
import sys
from pathlib import Path

from vasctk.phantoms.builtin import BUILTIN

from .conftest import slow

ROOT = Path(__file__).resolve().parents[1]


def test_the_docs_site_builds_without_a_warning(tmp_path):
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    res = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(tmp_path / "site")],
        cwd=ROOT, capture_output=True, text=True, timeout=slow(300), env=env,
    )  # fmt: skip
    assert res.returncode == 0, res.stderr[-3000:]
    assert 'not included in the "nav"' not in res.stderr, res.stderr  # every page reachable
    assert "unrecognized relative link" not in res.stderr, res.stderr
    api_page = (tmp_path / "site" / "api" / "api" / "index.html").read_text()
    assert "vasctk.api.train" in api_page  # pages generated from the docstrings
    for page in (tmp_path / "site" / "api").rglob("*.html"):  # cross-references, not roles
        raw = re.findall(r":(?:class|func|mod|meth|attr):`", page.read_text())
        assert not raw, f"{page}: {len(raw)} Sphinx roles shown as text"
    physics_page = (tmp_path / "site" / "api" / "physics" / "index.html").read_text()
    assert 'href="../config/#vasctk.config.backends.WireParams"' in physics_page
    assert (tmp_path / "site" / "gallery" / "phantom_fig1.png").is_file()


def test_the_gallery_draws_every_built_in_phantom():
    gallery = (ROOT / "docs" / "gallery" / "phantoms.md").read_text()
    for name in BUILTIN:
        assert (ROOT / "docs" / "gallery" / f"phantom_{name}.png").is_file(), name
        assert f"phantom_{name}.png" in gallery, name


def _documented_commands() -> list[tuple[str, tuple[str, ...], list[str]]]:
    """Every ``vasctk <command> key=value ...`` line in the README, docs/ and examples/ that
    names concrete values (lines with placeholders like ``<run dir>`` or ``...`` are left)."""
    commands = "train|eval|rollout|record|phantom show|robot emulate|robot calibrate|robot check"
    pattern = re.compile(rf"\s*(?:\$\s*)?(vasctk (?:{commands})\b[^#`]*)")
    found = []
    pages = [ROOT / "README.md", ROOT / "examples" / "README.md", *(ROOT / "docs").glob("*.md"),
             *(ROOT / "docs" / "guide").glob("*.md")]  # fmt: skip
    for page in pages:
        for line in page.read_text().replace("\\\n", " ").splitlines():  # join continued lines
            m = pattern.match(line)
            if not m or any(s in m.group(1) for s in ("<", "...", "$", "\\")):
                continue
            words = m.group(1).split()
            args = [w for w in words[2:] if "=" in w and not w.startswith("-")]
            named = tuple(words[1:3]) if words[1] in ("phantom", "robot") else (words[1],)
            found.append((f"{page.name}: {m.group(1).strip()}", named, args))
    return found


def _first_of_sweep(arg: str) -> str:
    """``seed=0,1,2`` → ``seed=0`` (a comma inside brackets is a list, not a sweep)."""
    key, value = arg.split("=", 1)
    depth, cut = 0, len(value)
    for i, ch in enumerate(value):
        depth += ch in "[("
        depth -= ch in "])"
        if ch == "," and depth == 0:
            cut = i
            break
    return f"{key}={value[:cut]}"


def test_every_command_the_docs_show_composes():
    """A key the README shows must exist and take the value shown (the README's own mask
    example once failed on integer pixels)."""
    from omegaconf import OmegaConf

    from vasctk.cli import COMMANDS
    from vasctk.config.compose import compose_node
    from vasctk.config.validate import validate

    commands = _documented_commands()
    assert len(commands) >= 15
    for where, words, args in commands:
        # each command composes its own node (the experiment and the command's arguments)
        schema = next(c.schema for c in COMMANDS if c.words == words)
        overrides = [_first_of_sweep(a) for a in args if not a.startswith("hydra")]
        try:
            validate(OmegaConf.to_object(compose_node(overrides, schema)))
        except Exception as e:  # report which documented command fails
            raise AssertionError(f"{where}\n  {type(e).__name__}: {e}") from e


# The word means something to a user only as an ONNX Runtime session or a pytest scope;
# anywhere else it is development history, which belongs in CHANGELOG.md
SESSION_MEANINGS = ("ONNX Runtime session", 'scope="session"')


def test_the_product_speaks_of_the_project_not_of_how_it_was_built():
    word = re.compile(r"\b" + "ses" + r"sions?\b", re.IGNORECASE)
    files = [ROOT / "README.md", ROOT / "mkdocs.yml"]
    for folder, patterns in (("docs", ("*.md", "*.html")), ("conf", ("*.yaml",)),
                             ("vasctk", ("*.py", "*.yaml")), ("tests", ("*.py",)),
                             ("examples", ("*.py", "*.md"))):  # fmt: skip
        files += [p for pattern in patterns for p in (ROOT / folder).rglob(pattern)]
    found = []
    for path in files:
        text = path.read_text(errors="replace")
        for meaning in SESSION_MEANINGS:
            text = text.replace(meaning, "")
        found += [f"{path.relative_to(ROOT)}:{i}" for i, line in enumerate(text.splitlines(), 1)
                  if word.search(line)]  # fmt: skip
    assert not found, "development history in: " + ", ".join(found[:20])


def test_the_results_table_is_what_make_results_generates():
    """The README's results table and docs/results/index.md are rebuilt from the archived
    studies by `make results`; editing either by hand, or an archive that changed, fails
    here."""
    from vasctk.report.summary import index_page, readme_with_table, rows

    found = rows(ROOT / "docs" / "results")
    assert len(found) >= 5
    for row in found:  # each row rests on several seeds and has its baselines
        assert row.seeds >= 3 and len(row.seed_rates) == row.seeds, row.preset
        assert row.low <= row.mean <= row.high, row.preset
        assert set(row.baselines) == {"expert", "forward", "random"}, row.preset
    index = (ROOT / "docs" / "results" / "index.md").read_text()
    assert index == index_page(found), "docs/results/index.md is stale: run `make results`"
    readme = (ROOT / "README.md").read_text()
    assert readme == readme_with_table(readme, found), "README's table is stale: `make results`"


def test_the_speed_tables_are_what_the_newest_bench_file_gives():
    """The README's and the benchmarks guide's speed tables are generated from the newest
    file under docs/benchmarks/ (`make results`); a hand edit or a newer file fails here.
    That file names the machine and the commit its numbers were measured on."""
    from vasctk.bench.record import latest, read
    from vasctk.bench.table import table, with_table

    bench = latest(ROOT / "docs" / "benchmarks")
    sections = read(bench)
    assert {"env", "learning"} <= set(sections)
    for section in sections.values():
        assert section["machine"]["cpu"] and section["machine"]["logical_cores"]
        assert len(section["commit"]) == 40 and not section["dirty"]
    rows = [row for row in table(bench).splitlines() if row.startswith("| ") and "---" not in row]
    assert len(rows) >= 12  # the header and a row per measure
    for page in (ROOT / "README.md", ROOT / "docs" / "guide" / "benchmarks.md"):
        text = page.read_text()
        assert text == with_table(text, bench, str(page)), f"{page.name}: `make results`"
