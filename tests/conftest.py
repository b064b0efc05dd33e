"""Shared pytest fixtures.

`shared_dir` is the `../shared` folder beside the repository (real scenes, design notes). A fresh
clone does not have it, so tests that need it skip instead of failing. `default_scene` is the
built-in room and `cpu_renderer(width, height, ...)` a Renderer of it on the CPU, the setup many
test modules share.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
SHARED_DIR = REPO_ROOT.parent / "shared"
SHARED_SKIP_REASON = "../shared not present (fresh clone): shared scenes unavailable"

# Let the suite run from a plain checkout even when the package is not installed.
try:
    import fovray  # noqa: F401
except ImportError:
    sys.path.insert(0, str(REPO_ROOT / "src"))


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    if not SHARED_DIR.is_dir():
        pytest.skip(SHARED_SKIP_REASON)
    return SHARED_DIR


@pytest.fixture(scope="session")
def shared_scenes_dir(shared_dir: Path) -> Path:
    d = shared_dir / "scenes"
    if not d.is_dir():
        pytest.skip(SHARED_SKIP_REASON)
    return d


@pytest.fixture(scope="session")
def default_scene():
    """The built-in room (`load_scene(None)`), loaded once; tests must not modify it."""
    from fovray.scene import load_scene

    return load_scene(None)


@pytest.fixture(scope="session")
def cpu_renderer(default_scene):
    """A factory: `cpu_renderer(width, height, scene=None, **kw)` is a Renderer on the CPU with no
    notices, of `scene` or else the built-in room. Each call builds a new one."""
    from fovray.render import Renderer

    def make(width: int, height: int, scene=None, **kw):
        kw.setdefault("notice", None)
        return Renderer(default_scene if scene is None else scene, width=width, height=height, device="cpu", **kw)

    return make


@pytest.fixture(autouse=True)
def _no_ctrl_c_repeats_into_the_next_test():
    """A test that raises SIGINT (the CLI's Ctrl-C tests) leaves fovray.interrupts' watchdog
    repeating it until a command says it has it, and the Ctrl-C on record: forget both after every
    test, so that no repeat lands in the next one and no output of the next one is refused."""
    yield
    if "fovray.interrupts" in sys.modules:
        sys.modules["fovray.interrupts"].forget()
