"""Scenes: triangles, materials, textures, lights, a camera and gaze targets, as plain numpy data.

Everything is flattened to world space at load time (node transforms applied), so the renderer
sees one triangle soup with a material id per triangle. GPU upload happens in the pipeline.

Conventions
- vertices in metres, +Y up unless the scene says otherwise (`Scene.up`);
- UVs follow glTF: (0, 0) is the top-left of the image, v grows downwards; texel (row, col) =
  (v * h, u * w); textures repeat;
- colours are linear RGB(A); sRGB-encoded textures (glTF baseColorTexture) are decoded on load.
- triangles wind counter-clockwise seen from the front: the face normal is
  normalize(cross(v1 - v0, v2 - v0)) (mirroring node transforms are compensated on load);
  `Scene.normals`, when set, are unit per-vertex shading normals on that same side.

Entry points: `load_scene(path)` for files (scene.json / directory, .glb/.gltf, .obj, .ply) and
`default_scene()` for the built-in room that needs no files. Bad input raises `FovrayError` with
one line that names the bad value and what is allowed. `Scene.input_files` lists every file a
load read; `same_file(a, b)` tells whether an output path would overwrite one of them.

Modules: model (the data classes, bounds helpers), scene_json (the schema), gltf + gltf_checks,
trimesh_formats (OBJ/MTL, PLY), room (the built-in scene), soup (one triangle soup from many
primitives), files (reading and recording input files), values (shared validation helpers),
loader (load_scene).
"""

from ..color import srgb_to_linear
from .files import is_input, same_file
from .loader import SCENE_EXTENSIONS, load_scene
from .model import (CameraSpec, Environment, GazeTarget, Light, Material, Scene, TextureTransform, frame_bounds,
                    headlights)
from .room import default_scene
from .scene_json import MESH_EXTENSIONS

__all__ = [
    "CameraSpec", "Environment", "GazeTarget", "Light", "Material", "Scene", "MESH_EXTENSIONS", "SCENE_EXTENSIONS",
    "default_scene", "frame_bounds", "headlights", "is_input", "load_scene", "same_file", "srgb_to_linear", "TextureTransform",
]
