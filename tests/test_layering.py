"""The layering of docs/ARCHITECTURE.md, enforced by reading every import of the packages."""

from __future__ import annotations

import ast

from conftest import REPO

PACKAGES = ("fileio", "planners", "scenes", "renderers", "e2e")
#: package -> the project packages it may import (besides itself)
ALLOWED = {
    "fileio": set(),
    "planners": {"fileio"},
    "scenes": {"fileio", "planners"},
    "renderers": {"fileio", "scenes"},
    "e2e": {"fileio", "planners", "scenes", "renderers"},
}


def imports_of(path) -> list[tuple[int, str]]:
    """(line, top-level module) of every import in a file, function-level ones included."""
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [(node.lineno, a.name.split(".")[0]) for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            out.append((node.lineno, node.module.split(".")[0]))
    return out


def violations() -> list[str]:
    found = []
    for pkg in PACKAGES:
        for path in sorted((REPO / pkg).rglob("*.py")):
            for line, mod in imports_of(path):
                if mod in PACKAGES and mod != pkg and mod not in ALLOWED[pkg]:
                    found.append(f"{path.relative_to(REPO)}:{line} imports {mod}")
    return found


def test_packages_respect_the_layering():
    assert violations() == []


def test_the_check_sees_violations(tmp_path, monkeypatch):
    import test_layering

    (tmp_path / "planners").mkdir()
    (tmp_path / "planners" / "bad.py").write_text(
        "def f():\n    from e2e.model import load_e2e\n    import renderers.offscreen\n")
    for pkg in PACKAGES[:1] + PACKAGES[2:]:
        (tmp_path / pkg).mkdir()
    monkeypatch.setattr(test_layering, "REPO", tmp_path)
    assert violations() == ["planners/bad.py:2 imports e2e", "planners/bad.py:3 imports renderers"]


def test_the_architecture_page_states_the_same_rules():
    text = (REPO / "docs" / "ARCHITECTURE.md").read_text()
    for pkg, allowed in ALLOWED.items():
        line = next(ln for ln in text.splitlines() if ln.startswith(f"| `{pkg}/`"))
        named = {p for p in PACKAGES if f"`{p}`" in line.split("|")[2]}
        assert named == allowed, (pkg, line)
