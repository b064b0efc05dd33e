"""`fovray scenes [DIR]`: the scenes a folder holds, with what a user picks one by (triangles, gaze
targets, the licence's name)."""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

from ..errors import FovrayError
from ..options import add_common_arguments, path_option

MESH_SUFFIXES = (".glb", ".gltf", ".obj", ".ply")
LICENCE_NAMES = ("license", "licence", "copying")
LICENCE_WIDTH = 40  # characters of a licence's name the table shows
# licence names a file's first lines may give, as the table prints them
KNOWN_LICENCES = ((r"\bCC[- ]?BY[- ]?SA[- ]?(\d\.\d)", "CC BY-SA {0}"), (r"\bCC[- ]?BY[- ]?NC[- ]?(\d\.\d)", "CC BY-NC {0}"),
                  (r"\bCC[- ]?BY[- ]?(\d\.\d)", "CC BY {0}"), (r"\bCC0\b", "CC0"),
                  (r"Creative Commons Attribution[- ](\d\.\d)", "CC BY {0}"), (r"\bpublic domain\b", "public domain"),
                  (r"\bMIT License\b", "MIT"), (r"\bApache License,? Version 2\.0", "Apache-2.0"))


def add_parser(sub):
    s = sub.add_parser("scenes", help="list the scenes in a folder (default ../shared/scenes)")
    s.add_argument("dir", nargs="?", default=None, help="folder of scenes (default ../shared/scenes if present)")
    s.add_argument("--json", action="store_true", help="machine-readable output")
    add_common_arguments(s)
    return s


def run(args) -> int:
    folder = path_option(args.dir, "scenes folder") if args.dir is not None else default_scenes_dir()
    if folder is None:
        raise FovrayError("no scenes folder: ../shared/scenes is not beside this folder or the repository; "
                          "give one (fovray scenes DIR); `fovray render` alone renders the built-in room")
    rows = list_scenes(folder)
    print(json.dumps(rows, indent=1) if args.json else format_scenes(rows, folder))
    return 0


def default_scenes_dir() -> Path | None:
    """../shared/scenes beside the current folder (where the README's commands run), else beside
    the repository this package lives in; None when neither exists."""
    from ..options import SHARED_SCENES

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


def licence_name(p: Path) -> str | None:
    """The licence's name: scene.json's `license` (its first clause, before any parenthesis or
    semicolon: the rest is in the licence file), else a known
    name in the first lines of the licence file, else 'see FILE'; None without either."""
    doc = p / "scene.json" if p.is_dir() else None
    if doc is not None and doc.is_file():
        try:
            text = json.loads(doc.read_text()).get("license")
        except (OSError, ValueError, AttributeError):
            text = None
        if isinstance(text, str) and text.strip():
            return short(re.split(r" \(|;", text, maxsplit=1)[0].strip())
    name = licence_file(p)
    if name is None:
        return None
    try:
        with open(p / name, errors="replace") as f:
            head = "".join(f.readline() for _ in range(10))
    except OSError:
        return f"see {name}"
    for pattern, label in KNOWN_LICENCES:
        m = re.search(pattern, head, re.IGNORECASE)
        if m:
            return label.format(*m.groups())
    return f"see {name}"


def short(text: str) -> str:
    return text if len(text) <= LICENCE_WIDTH else text[:LICENCE_WIDTH - 3].rstrip() + "..."


def list_scenes(folder) -> list[dict]:
    """One row per scene: name, path, triangles, gaze targets, licence name and file; a scene that
    does not load gets its one-line error instead."""
    from ..scene import load_scene

    rows = []
    for p in scene_entries(folder):
        row = {"name": p.stem if p.is_file() else p.name, "path": str(p), "licence": licence_name(p),
               "licence_file": licence_file(p)}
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
    lw = max(12, *(len(r["licence"] or "-") for r in rows))
    lines = [f"{'scene':<{w}} {'triangles':>10}  {'licence':<{lw}} gaze targets"]
    for r in rows:
        lic = r["licence"] or "-"
        if "error" in r:
            lines.append(f"{r['name']:<{w}} {'-':>10}  {lic:<{lw}} does not load: {r['error']}")
        else:
            lines.append(f"{r['name']:<{w}} {r['triangles']:>10,}  {lic:<{lw}} "
                         f"{', '.join(r['gaze_targets']) or '-'}")
    lines.append(f"({len(rows)} in {os.fspath(folder)}; render one with: fovray render {rows[0]['path']})")
    return "\n".join(lines)
