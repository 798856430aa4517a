"""The parts' imports, as the architecture guide's table allows them: a new import across
parts, or a new part, has to be written into the table (and so be seen) first. Imports inside
functions count as much as those at the top of a file (only ``if TYPE_CHECKING:`` is aside),
and the table's rows are the layers, lowest first: no part imports one below it in the table."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "vasctk"
TABLE_HEAD = "| part (lowest layer first) | imports, at module level or inside functions |"
GUIDE = ROOT / "docs" / "guide" / "architecture.md"


def _rows() -> list[tuple[list[str], set[str]]]:
    """The architecture guide's table, lowest layer first: the parts of each row (first
    column) and the parts they may import."""
    text = GUIDE.read_text()
    assert TABLE_HEAD in text, f"{GUIDE} lost its table of what each part imports"
    rows = text.split(TABLE_HEAD, 1)[1].split("\n\n", 1)[0].splitlines()[2:]
    out = []
    for row in rows:
        cells = [c.strip() for c in row.strip().strip("|").split("|")]
        imports = set(re.findall(r"`(\w+)`", cells[1].split("(")[0]))
        out.append((re.findall(r"`(\w+)`", cells[0]), imports))
    return out


def _allowed() -> dict[str, set[str]]:
    """Each part and the parts it may import."""
    return {part: imports for parts, imports in _rows() for part in parts}


def _runtime_imports(tree: ast.Module) -> list[ast.ImportFrom | ast.Import]:
    """Every import that can run: at module level or inside a function, a branch, a
    ``try`` or a ``match``; those under ``if TYPE_CHECKING:`` (annotations only) aside."""
    found: list[ast.ImportFrom | ast.Import] = []

    def visit(node: ast.AST) -> None:
        test = node.test if isinstance(node, ast.If) else None
        if isinstance(test, ast.Name) and test.id == "TYPE_CHECKING":
            for child in node.orelse:  # type: ignore[attr-defined]
                visit(child)
            return
        if isinstance(node, (ast.ImportFrom, ast.Import)):
            found.append(node)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found


def _imports() -> dict[str, dict[str, str]]:
    """part → {part it imports: the first file that does}."""
    out: dict[str, dict[str, str]] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE)
        if rel.parts[0] == "conf":
            continue
        part = rel.parts[0].removesuffix(".py")
        out.setdefault(part, {})
        if part == "__init__":
            continue
        for node in _runtime_imports(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.name.startswith("vasctk.") and alias.name.split(".")[1] != part:
                        out[part].setdefault(alias.name.split(".")[1], str(rel))
                continue
            if node.level == 0:
                if not (node.module or "").startswith("vasctk."):
                    continue
                target = node.module.split(".")[1:]
            else:
                base = list(rel.parts[:-1])[: len(rel.parts) - node.level]
                target = base + (node.module.split(".") if node.module else [])
            if target and target[0] != part:  # the package root (CONF_DIR, ENV_ID) aside
                out[part].setdefault(target[0], str(rel))
    out.pop("__init__", None)
    return out


def test_every_part_imports_only_what_the_readme_table_allows():
    allowed, imports = _allowed(), _imports()
    unlisted = sorted(set(imports) - set(allowed))
    assert not unlisted, f"parts missing from {GUIDE.name}'s import table: {unlisted}"
    breaches = [
        f"{part} imports {target} ({where})"
        for part, targets in imports.items()
        for target, where in targets.items()
        if target not in allowed[part]
    ]
    assert not breaches, f"imports {GUIDE.name}'s table does not allow: " + "; ".join(breaches)


def test_no_part_imports_a_part_of_a_lower_row():
    """The table's rows are the layers, lowest first: each part imports only parts of the
    rows above its own, so no import runs from a lower layer up to a higher one."""
    seen: set[str] = set()
    upward = []
    for parts, imports in _rows():
        upward += [f"{part} -> {target}" for part in parts for target in imports - seen]
        seen.update(parts)
    assert not upward, f"imports up the layers of {GUIDE.name}'s table: " + "; ".join(upward)


def test_the_import_reader_sees_imports_inside_functions_and_not_type_checking_ones():
    tree = ast.parse(
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from vasctk.env import core\n"
        "def build(cfg):\n    match cfg:\n        case 1:\n"
        "            from ..physics.pybullet_backend import PyBulletBackend\n"
        "    import vasctk.robot.backend\n"
    )
    found = [getattr(n, "module", None) or n.names[0].name for n in _runtime_imports(tree)]
    assert found == ["typing", "physics.pybullet_backend", "vasctk.robot.backend"]


def test_the_allowed_imports_have_no_cycle():
    allowed = _allowed()
    state: dict[str, str] = {}

    def visit(part: str, path: list[str]) -> None:
        state[part] = "open"
        for target in allowed.get(part, ()):
            assert state.get(target) != "open", "import cycle: " + " -> ".join([*path, target])
            if target not in state:
                visit(target, [*path, target])
        state[part] = "done"

    for part in allowed:
        if part not in state:
            visit(part, [part])


# one algorithm or one backend may be longer: each reads as one piece
LONG_ALLOWED = {
    "algos/discrete_sac.py",
    "algos/continuous_sac.py",
    "physics/pybullet_backend.py",
    "physics/mujoco_backend.py",
}


def test_no_file_is_over_400_lines_but_one_algorithm_or_one_backend():
    long = {
        str(p.relative_to(PACKAGE)): n
        for p in PACKAGE.rglob("*.py")
        if (n := len(p.read_text().splitlines())) > 400
    }
    assert set(long) <= LONG_ALLOWED, f"split these files: {long}"


def test_the_configs_name_no_implementation_and_no_class_is_found_by_a_built_name():
    """config/ imports nothing of vasctk but config/ (and the package root's constants),
    at module level or inside functions; no module finds a class by a name it builds."""
    for path in (PACKAGE / "config").rglob("*.py"):
        rel = path.relative_to(PACKAGE)
        for node in _runtime_imports(ast.parse(path.read_text())):
            module = getattr(node, "module", None) or ""
            level = getattr(node, "level", 0)
            assert level <= 1 or module == "", f"{rel} imports {'.' * level}{module}"
            assert not module.startswith("vasctk.") or module.startswith("vasctk.config"), rel
    built = [
        f"{path.relative_to(PACKAGE)}:{line}"
        for path in PACKAGE.rglob("*.py")
        for line in _built_lookups(ast.parse(path.read_text()))
    ]
    assert not built, f"a name built at run time looked up: {built}"


def _built_lookups(tree: ast.Module) -> list[int]:
    """Lines of ``getattr`` / ``hasattr`` given a name built at run time (an f-string, a
    concatenation, a call)."""
    return [
        node.lineno
        for node in ast.walk(tree)
        if isinstance(node, ast.Call)
        and isinstance(node.func, ast.Name)
        and node.func.id in ("getattr", "hasattr")
        and len(node.args) > 1
        and isinstance(node.args[1], (ast.JoinedStr, ast.BinOp, ast.Call))
    ]


def test_the_lookup_check_sees_a_name_built_at_run_time():
    """What the configs did before, and lookups of a name given as it is."""
    old = 'getattr(rewards, type(self).__name__.replace("Term", "Reward"))(**asdict(self))'
    assert _built_lookups(ast.parse(old)) == [1]
    assert _built_lookups(ast.parse('getattr(self, "x"), getattr(self, term)')) == []
