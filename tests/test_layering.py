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


#: e2e's rooms, one folder a job: none imports another; of e2e's own top level a room may use
#: only what they share (``e2e.common``) and the checkpoints of a mapper with its planner
#: (``e2e.model``). The commands at the top level use them all.
ROOMS = ("nav", "arm", "anytime")
ROOM_MAY_IMPORT = {"e2e.common", "e2e.model"}
#: e2e's shared modules: ``common`` imports nothing of e2e, ``model`` only the rooms and common
SHARED = {"e2e.common": set(), "e2e.model": {"e2e.common", "e2e.nav", "e2e.arm"}}


def module_of(path) -> str:
    rel = path.relative_to(REPO).with_suffix("")
    parts = rel.parts[:-1] if rel.name == "__init__" else rel.parts
    return ".".join(parts)


def e2e_graph(root=None) -> dict[str, set[str]]:
    """Module -> the e2e modules it imports (function-level imports included)."""
    root = root or REPO
    modules = {module_of(p) for p in (root / "e2e").rglob("*.py")}
    graph = {}
    for path in sorted((root / "e2e").rglob("*.py")):
        found = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                found |= {a.name for a in node.names if a.name.startswith("e2e")}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module \
                    and node.module.split(".")[0] == "e2e":
                for a in node.names:
                    sub = f"{node.module}.{a.name}"
                    found.add(sub if sub in modules else node.module)
        graph[module_of(path)] = found - {module_of(path), "e2e"}
    return graph


def room_of(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 2 and parts[1] in ROOMS else None


def room_violations(graph: dict[str, set[str]]) -> list[str]:
    found = []
    for mod, targets in sorted(graph.items()):
        for t in sorted(targets):
            room, other = room_of(mod), room_of(t)
            if room and other and other != room:
                found.append(f"{mod} (room {room}) imports {t} (room {other})")
            elif room and not other and t not in ROOM_MAY_IMPORT:
                found.append(f"{mod} (room {room}) imports {t}")
            elif mod in SHARED and not any(t == a or t.startswith(a + ".")
                                           for a in SHARED[mod]):
                found.append(f"{mod} (shared) imports {t}")
    return found


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every import cycle, each once (from its smallest module)."""
    out = []

    def walk(path):
        for t in sorted(graph.get(path[-1], ())):
            if t == path[0]:
                out.append(path[:])
            elif t not in path and t > path[0]:
                walk(path + [t])

    for start in sorted(graph):
        walk([start])
    return out


def test_e2e_is_in_rooms_without_import_cycles():
    graph = e2e_graph()
    assert {room_of(m) for m in graph} >= set(ROOMS)
    assert room_violations(graph) == []
    assert cycles(graph) == []
    # the three commands of the design card stay where they were
    for command in ("render_dataset", "train", "anytime_eval"):
        assert (REPO / "e2e" / f"{command}.py").exists()


def test_the_room_check_sees_violations():
    graph = {"e2e.nav.a": {"e2e.arm.b", "e2e.train"}, "e2e.arm.b": {"e2e.common"},
             "e2e.common": {"e2e.nav.a"}, "e2e.train": {"e2e.nav.a"}}
    assert room_violations(graph) == ["e2e.common (shared) imports e2e.nav.a",
                                      "e2e.nav.a (room nav) imports e2e.arm.b (room arm)",
                                      "e2e.nav.a (room nav) imports e2e.train"]
    assert cycles(graph) == [["e2e.arm.b", "e2e.common", "e2e.nav.a"],
                             ["e2e.nav.a", "e2e.train"]]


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
