"""The layers stay honest: no import cycles between fovray's modules (imports inside functions
count too, and so does a package importing its own modules), no reaching into another module's
_private names, nothing imports the CLI, no module over 600 lines and no class over 250 (issue 29:
a file or a class a reader takes in at once, cut by responsibility rather than sized to a cap)."""

from __future__ import annotations

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[2] / "src" / "fovray"
MAX_MODULE_LINES = 600
MAX_CLASS_LINES = 250
# Over the limit until the work named lands; an entry that has come under it fails the test, so the
# list only shrinks (remove the line when that work merges).
PENDING_CLASSES: dict[str, str] = {}  # class -> the issue that brings it under the limit


def _modules(src: Path = SRC) -> dict[str, Path]:
    mods = {}
    for p in sorted(src.rglob("*.py")):
        parts = p.relative_to(src.parent).with_suffix("").parts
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
                own = [n for n in names if f"{target}.{n}" not in mods]
                if target in mods and (own or not names):  # names defined by the target itself
                    out.append((name, target, own))
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name in mods:
                        out.append((name, a.name, []))
    return out


def _graph(mods) -> dict[str, set[str]]:
    """Every explicit import is an edge, a package's imports of its own modules included: the root's
    lazy `__getattr__` importing `pipeline` while `render.renderer` took `__version__` from the root
    was a cycle that exempting those edges hid. A module's implicit import of its parent package is
    no edge: Python runs a package's __init__ before its modules, which is how packages work; an
    explicit import of a package's own names from below it is what closes a loop."""
    graph: dict[str, set[str]] = {m: set() for m in mods}
    for a, b, _ in _imports(mods):
        if a != b:
            graph[a].add(b)
    return graph


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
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
    return cycles


def test_no_import_cycles():
    cycles = _cycles(_graph(_modules()))
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def _tree(root: Path, files: dict[str, str]) -> dict[str, Path]:
    for rel, text in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    return _modules(root / "fovray")


def test_a_cycle_through_the_package_root_is_caught(tmp_path):
    # main before issue 29: render/renderer took __version__ from the root, whose lazy __getattr__
    # imported pipeline, which imported render, whose __init__ imports renderer
    old = {"fovray/__init__.py": "def __getattr__(name):\n    from . import pipeline\n    return pipeline.Renderer\n",
           "fovray/pipeline.py": "from .render import Renderer\n",
           "fovray/render/__init__.py": "from .renderer import Renderer\n",
           "fovray/render/renderer.py": "from .. import __version__\n\nclass Renderer:\n    pass\n"}
    cycles = _cycles(_graph(_tree(tmp_path / "old", old)))
    assert ["fovray", "fovray.pipeline", "fovray.render", "fovray.render.renderer", "fovray"] in cycles
    new = {**old, "fovray/_version.py": "__version__ = '0'\n",
           "fovray/render/renderer.py": "from .._version import __version__\n\nclass Renderer:\n    pass\n"}
    assert _cycles(_graph(_tree(tmp_path / "new", new))) == []


def test_a_package_importing_its_modules_is_no_cycle_by_itself(tmp_path):
    # viewer's __init__ imports its modules, which import each other with `from . import x`
    mods = _tree(tmp_path, {"fovray/__init__.py": "", "fovray/viewer/__init__.py": "from .core import run\n",
                            "fovray/viewer/core.py": "from . import state\n\ndef run():\n    pass\n",
                            "fovray/viewer/state.py": "from .. import errors\n", "fovray/errors.py": ""})
    assert _cycles(_graph(mods)) == []


def test_no_module_reaches_into_another_modules_private_names():
    bad = [f"{a} imports {n} from {b}" for a, b, names in _imports(_modules()) for n in names
           if n.startswith("_") and not n.startswith("__") and a != b]
    assert not bad, "; ".join(bad)


def test_nothing_imports_the_cli():
    # `python -m fovray` is the command line's other entry point, not a layer below it
    bad = [a for a, b, _ in _imports(_modules()) if b == "fovray.cli" and a not in ("fovray.cli", "fovray.__main__")]
    assert not bad, f"modules importing the CLI: {bad}"


def _class_sizes(path: Path) -> dict[str, int]:
    """Lines of every class, nested ones too (by qualified name), its decorators included."""
    out = {}

    def walk(node, prefix):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.ClassDef):
                first = min([child.lineno] + [d.lineno for d in child.decorator_list])
                out[prefix + child.name] = child.end_lineno - first + 1
                walk(child, prefix + child.name + ".")
            elif isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                walk(child, prefix + child.name + ".<locals>.")
            else:
                walk(child, prefix)

    walk(ast.parse(path.read_text(), str(path)), "")
    return out


def test_modules_stay_small():
    big = {m: n for m, p in _modules().items() if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES}
    assert not big, f"modules over {MAX_MODULE_LINES} lines: {big}"


def test_classes_stay_small():
    sizes = {f"{m}.{c}": n for m, p in _modules().items() for c, n in _class_sizes(p).items()}
    big = {c: n for c, n in sizes.items() if n > MAX_CLASS_LINES and c not in PENDING_CLASSES}
    assert not big, f"classes over {MAX_CLASS_LINES} lines: {big}"
    done = [c for c in PENDING_CLASSES if sizes.get(c, 0) <= MAX_CLASS_LINES]
    assert not done, f"now at most {MAX_CLASS_LINES} lines (or gone): remove from PENDING_CLASSES: {done}"


def test_class_sizes_are_measured_by_the_syntax_tree(tmp_path):
    p = tmp_path / "m.py"
    p.write_text('import dataclasses\n\n\n@dataclasses.dataclass\nclass A:\n    x: int = 0\n\n    class B:\n'
                 '        pass\n\n\ndef f():\n    if True:\n        class C:\n            """doc"""\n\n'
                 '            y = 1\n')
    assert _class_sizes(p) == {"A": 6, "A.B": 2, "f.<locals>.C": 4}
