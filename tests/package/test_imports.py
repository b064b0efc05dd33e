"""The import graph of the CLI, options and viewer modules: no cycles (counting imports inside
functions), nothing imports the CLI, and no `from .x import _private` across modules."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src" / "fovray"
OURS = ("fovray.cli", "fovray.options", "fovray.progress")


def _module_name(path: Path) -> str:
    rel = path.relative_to(SRC.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path, name: str) -> list[tuple[str, list[str]]]:
    """(imported module, names) for every import in the file, at any depth."""
    pkg = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(a.name, []) for a in node.names if a.name.startswith("fovray")]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if not mod.startswith("fovray"):
                continue
            names = [a.name for a in node.names]
            subs = [n for n in names if (SRC.parent / (mod.replace(".", "/") + "/" + n + ".py")).is_file()]
            out += [(f"{mod}.{n}", []) for n in subs]  # `from . import window`: the submodule itself
            if len(subs) < len(names):
                out.append((mod, [n for n in names if n not in subs]))
    return out


def _graph() -> dict[str, set[str]]:
    g = {}
    modules = {_module_name(p): p for p in SRC.rglob("*.py")}
    for name, path in modules.items():
        g[name] = {m for m, _ in _imports(path, name) if m in modules and m != name}
    return g


def _ours(name: str) -> bool:
    return name in OURS or name.split(".")[:2] in (["fovray", "viewer"], ["fovray", "commands"])


def test_no_cycles_through_the_cli_options_or_viewer():
    g = _graph()

    def reaches(a, b, seen=None):
        seen = set() if seen is None else seen
        for n in g.get(a, ()):
            if n == b or (n not in seen and not seen.add(n) and reaches(n, b, seen)):
                return True
        return False

    cycles = [(a, b) for a in g if _ours(a) for b in g[a] if reaches(b, a)
              and not (b == "fovray.viewer" and a.startswith("fovray.viewer."))]
    assert cycles == []


def test_package_init_is_imported_only_from_outside():
    # fovray.viewer's __init__ imports its submodules; none of them may import the package back
    g = _graph()
    assert [m for m in g if m.startswith("fovray.viewer.") and "fovray.viewer" in g[m]] == []


def test_nothing_imports_the_cli():
    # the command line is the top layer; only `python -m fovray` (its other entry point) runs it
    g = _graph()
    assert [m for m, deps in g.items() if "fovray.cli" in deps and m != "fovray.__main__"] == []


def test_no_private_names_imported_across_our_modules():
    bad = []
    for p in SRC.rglob("*.py"):
        name = _module_name(p)
        if not _ours(name):
            continue
        for mod, names in _imports(p, name):
            # dunders (__version__) are public by Python's convention
            bad += [f"{name}: from {mod} import {n}" for n in names
                    if n.startswith("_") and not (n.startswith("__") and n.endswith("__"))]
    assert bad == []
