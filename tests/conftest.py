"""Shared pytest fixtures.

`shared_dir` is the `../shared` folder beside the repository (real scenes, design notes). A fresh
clone does not have it, so tests that need it skip instead of failing.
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
