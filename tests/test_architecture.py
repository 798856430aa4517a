"""The parts' imports, as the architecture guide's table allows them: a new import across
parts, or a new part, has to be written into the table (and so be seen) first."""

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "vasctk"
TABLE_HEAD = "| part | imports at module level |"
GUIDE = ROOT / "docs" / "guide" / "architecture.md"


def _allowed() -> dict[str, set[str]]:
    """The architecture guide's table: each part (first column) and the parts it may import."""
    text = GUIDE.read_text()
    assert TABLE_HEAD in text, f"{GUIDE} lost its table of what each part imports"
    rows = text.split(TABLE_HEAD, 1)[1].split("\n\n", 1)[0].splitlines()[2:]
    allowed = {}
    for row in rows:
        cells = [c.strip() for c in row.strip().strip("|").split("|")]
        imports = set(re.findall(r"`(\w+)`", cells[1].split("(")[0]))
        for part in re.findall(r"`(\w+)`", cells[0]):
            allowed[part] = imports
    return allowed


def _module_level_imports(tree: ast.Module) -> list[ast.ImportFrom]:
    """``from ... import`` statements run at import time: not under ``if TYPE_CHECKING:``,
    not inside a function."""
    found = []

    def visit(body: list[ast.stmt]) -> None:
        for node in body:
            if isinstance(node, ast.ImportFrom):
                found.append(node)
            elif isinstance(node, ast.If):
                if not (isinstance(node.test, ast.Name) and node.test.id == "TYPE_CHECKING"):
                    visit(node.body)
                    visit(node.orelse)
            elif isinstance(node, ast.Try):
                visit(node.body)
                visit(node.orelse)
                visit(node.finalbody)
                for handler in node.handlers:
                    visit(handler.body)

    visit(tree.body)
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
        for node in _module_level_imports(ast.parse(path.read_text())):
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
