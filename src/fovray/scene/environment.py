"""scene.json's "environment": light from infinitely far away, for the path tracer.

    "environment": {"radiance": [r, g, b]}                     uniform radiance, W/(m^2 sr)
    "environment": {"map": "sky.hdr" | "sky.exr", "radiance": s}  an equirectangular map x s

The map (relative to the scene.json) is linear RGB, rows top (+up) to bottom, columns from -Z
round through +X (model.Environment). .exr is read with OpenEXR; .hdr (Radiance RGBE, flat or
run-length encoded scanlines) by the small reader below.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from ..errors import FovrayError
from .files import SceneFiles
from .model import Environment
from .soup import MAX_TEXTURE_PIXELS
from .values import check_keys, intensity3, short

ENV_KEYS = ("radiance", "map")
ENV_MAP_EXTENSIONS = (".hdr", ".exr")
MAX_ENV_BYTES = 1 << 30


def parse_environment(d, where: str, folder: Path, files: SceneFiles) -> Environment:
    w = f"{where}: environment"
    if not isinstance(d, dict):
        raise FovrayError(f"{w} {short(d)} is not usable: allowed an object with 'radiance' and/or 'map'")
    check_keys(d, ENV_KEYS, w)
    if "map" not in d:
        if "radiance" not in d:
            raise FovrayError(f"{w} is missing 'radiance' (3 numbers, linear RGB) or 'map' (an .hdr/.exr file)")
        return Environment(radiance=intensity3(d["radiance"], f"{w}.radiance"))
    rel = d["map"]
    if not isinstance(rel, str) or not rel or "\0" in rel or Path(rel).suffix.lower() not in ENV_MAP_EXTENSIONS:
        raise FovrayError(f"{w}.map {short(rel)} is not usable: allowed a path to a {'/'.join(ENV_MAP_EXTENSIONS)} file")
    scale = d.get("radiance", 1.0)
    if isinstance(scale, (int, float)) and not isinstance(scale, bool):
        scale = [scale] * 3
    rgb = intensity3(scale, f"{w}.radiance (the map's scale)")
    path = folder / rel
    data = files.read(path, "environment map", MAX_ENV_BYTES)
    m = read_exr(data, path) if path.suffix.lower() == ".exr" else read_hdr(data, path)
    if not np.isfinite(m).all() or (m < 0).any():
        raise FovrayError(f"environment map {path} is not usable: allowed finite, non-negative radiance")
    return Environment(radiance=rgb, map=m)


def read_exr(data: bytes, path) -> np.ndarray:
    import OpenEXR

    try:
        with OpenEXR.File(io.BytesIO(data)) as f:
            ch = f.channels()
            if "RGB" in ch:
                px = np.asarray(ch["RGB"].pixels, np.float32)
            else:
                px = np.stack([np.asarray(ch[c].pixels, np.float32) for c in "RGB"], axis=-1)
    except Exception as e:  # OpenEXR raises plain exceptions for every malformed file
        raise FovrayError(f"environment map {path} cannot be read as OpenEXR RGB: {str(e).splitlines()[0][:120]}") from None
    return np.ascontiguousarray(px[..., :3])


def read_hdr(data: bytes, path) -> np.ndarray:
    """Radiance RGBE (.hdr, '-Y h +X w' orientation), flat or new-style RLE scanlines."""
    bad = FovrayError(f"environment map {path} is not usable: allowed a Radiance RGBE (.hdr) file, -Y h +X w")
    end = data.find(b"\n\n")
    if not data.startswith(b"#?") or end < 0:
        raise bad
    nl = data.find(b"\n", end + 2)
    parts = data[end + 2:nl].split()
    if len(parts) != 4 or parts[0] != b"-Y" or parts[2] != b"+X":
        raise bad
    try:
        h, w = int(parts[1]), int(parts[3])
    except ValueError:
        raise bad from None
    if not (h >= 1 and w >= 1 and h * w <= MAX_TEXTURE_PIXELS):
        raise FovrayError(f"environment map {path} of {w}x{h} texels is not usable: allowed 1 .. {MAX_TEXTURE_PIXELS} texels")
    buf, pos = np.frombuffer(data, np.uint8), nl + 1
    out = np.zeros((h, w, 4), np.uint8)
    for y in range(h):
        if 8 <= w < 32768 and pos + 4 <= len(buf) and buf[pos] == 2 and buf[pos + 1] == 2 and buf[pos + 2] < 128:
            pos += 4
            for c in range(4):
                x = 0
                while x < w:
                    if pos >= len(buf):
                        raise bad
                    n = int(buf[pos])
                    run = n > 128
                    n -= 128 * run
                    # a run or a literal past the scanline's end, or past the file's, is a broken file
                    if n == 0 or x + n > w or pos + 1 + (1 if run else n) > len(buf):
                        raise bad
                    if run:
                        out[y, x:x + n, c] = buf[pos + 1]
                        pos += 2
                    else:
                        out[y, x:x + n, c] = buf[pos + 1:pos + 1 + n]
                        pos += 1 + n
                    x += n
        else:
            row = buf[pos:pos + 4 * w]
            if len(row) < 4 * w:
                raise bad
            out[y] = row.reshape(w, 4)
            pos += 4 * w
    e = out[..., 3].astype(np.int32)
    scale = np.where(e > 0, np.ldexp(1.0, e - 136), 0.0)
    return (out[..., :3].astype(np.float64) * scale[..., None]).astype(np.float32)
