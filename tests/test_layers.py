"""The layers stay honest: no import cycles between fovray's modules (imports inside functions
count too), no reaching into another module's _private names, nothing imports the CLI, and no
module grows past the size a reader takes in at once."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "fovray"
MAX_LINES = 520


def _modules() -> dict[str, Path]:
    mods = {}
    for p in sorted(SRC.rglob("*.py")):
        parts = p.relative_to(SRC.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        mods[name] = p
    return mods


def _resolve(current: str, is_pkg: bool, level: int, module: str | None) -> str:
    base = current.split(".") if is_pkg else current.split(".")[:-1]
    if level:
        base = base[: len(base) - (level - 1)]
        return ".".join(base + ([module] if module else []))
    return module or ""


def _imports(mods: dict[str, Path]):
    """(importer, imported module, names) for every import of a fovray module."""
    out = []
    for name, path in mods.items():
        is_pkg = path.name == "__init__.py"
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom):
                target = _resolve(name, is_pkg, node.level, node.module)
                names = [a.name for a in node.names]
                for n in names:  # `from . import x` imports the module x
                    if f"{target}.{n}" in mods:
                        out.append((name, f"{target}.{n}", []))
                if target in mods:
                    out.append((name, target, [n for n in names if f"{target}.{n}" not in mods]))
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name in mods:
                        out.append((name, a.name, []))
    return out


def _package_of(mod: str, mods) -> set[str]:
    """A package's __init__ runs whenever one of its modules is imported."""
    parts = mod.split(".")
    return {".".join(parts[:k]) for k in range(1, len(parts)) if ".".join(parts[:k]) in mods}


def test_no_import_cycles():
    mods = _modules()
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for a, b, _ in _imports(mods):
        if a != b and not b.startswith(a + "."):  # a package importing its own modules is how packages work
            graph[a].add(b)
    cycles, state, stack = [], {}, []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                cycles.append(stack[stack.index(n):] + [n])
            elif n not in state:
                visit(n)
        stack.pop()
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m)
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_no_module_reaches_into_another_modules_private_names():
    bad = [f"{a} imports {n} from {b}" for a, b, names in _imports(_modules()) for n in names
           if n.startswith("_") and not n.startswith("__") and a != b]
    assert not bad, "; ".join(bad)


def test_nothing_imports_the_cli():
    # `python -m fovray` is the command line's other entry point, not a layer below it
    bad = [a for a, b, _ in _imports(_modules()) if b == "fovray.cli" and a not in ("fovray.cli", "fovray.__main__")]
    assert not bad, f"modules importing the CLI: {bad}"


def test_modules_stay_small():
    big = {m: n for m, p in _modules().items() if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not big, f"modules over {MAX_LINES} lines: {big}"
