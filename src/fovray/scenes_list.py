"""`fovray scenes [DIR]`: the scenes a folder holds, with what a user picks one by."""

from __future__ import annotations

import os
from pathlib import Path

from .errors import FovrayError

MESH_SUFFIXES = (".glb", ".gltf", ".obj", ".ply")
LICENCE_NAMES = ("license", "licence", "copying")


def default_scenes_dir() -> Path | None:
    """../shared/scenes beside the current folder (where the README's commands run), else beside
    the repository this package lives in; None when neither exists."""
    from .options import SHARED_SCENES

    for d in (Path("..") / "shared" / "scenes", SHARED_SCENES):
        if d.is_dir():
            return d
    return None


def scene_entries(folder) -> list[Path]:
    """The loadable scenes in `folder`: sub-folders with a scene.json or one mesh, and mesh files."""
    d = Path(folder)
    if not d.is_dir():
        what = "is a file, not a folder" if d.exists() else "does not exist"
        raise FovrayError(f"scenes folder {str(d)!r} {what}: allowed a folder of scenes, e.g. ../shared/scenes")
    out = []
    for p in sorted(d.iterdir()):
        if p.is_dir():
            if (p / "scene.json").is_file() or any(q.suffix.lower() in MESH_SUFFIXES for q in p.iterdir()):
                out.append(p)
        elif p.suffix.lower() in MESH_SUFFIXES or p.name == "scene.json":
            out.append(p)
    return out


def licence_file(p: Path) -> str | None:
    if not p.is_dir():
        return None
    for q in sorted(p.iterdir()):
        if q.stem.lower() in LICENCE_NAMES or q.name.lower().startswith(LICENCE_NAMES):
            return q.name
    return None


def list_scenes(folder) -> list[dict]:
    """One row per scene: name, path, triangles, gaze targets, licence file; a scene that does not
    load gets its one-line error instead."""
    from .scene import load_scene

    rows = []
    for p in scene_entries(folder):
        row = {"name": p.stem if p.is_file() else p.name, "path": str(p), "licence": licence_file(p)}
        try:
            s = load_scene(p)
        except FovrayError as exc:
            row["error"] = str(exc)
        else:
            row.update(triangles=s.triangle_count, gaze_targets=[t.name for t in s.gaze_targets])
        rows.append(row)
    return rows


def format_scenes(rows: list[dict], folder) -> str:
    if not rows:
        return f"no scenes in {os.fspath(folder)}"
    w = max(len(r["name"]) for r in rows)
    lines = [f"{'scene':<{w}} {'triangles':>10}  {'licence':<12} gaze targets"]
    for r in rows:
        if "error" in r:
            lines.append(f"{r['name']:<{w}} {'-':>10}  {r['licence'] or '-':<12} does not load: {r['error']}")
        else:
            lines.append(f"{r['name']:<{w}} {r['triangles']:>10,}  {r['licence'] or '-':<12} "
                         f"{', '.join(r['gaze_targets']) or '-'}")
    lines.append(f"({len(rows)} in {os.fspath(folder)}; render one with: fovray render {rows[0]['path']})")
    return "\n".join(lines)
