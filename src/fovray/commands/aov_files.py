"""A rendered frame on disk, as `fovray render` writes it: PNG + JSON sidecar, and the AOVs as
.npy arrays or as multi-channel OpenEXR files with named layers.

What every AOV means (render.frame.AOV_DOCS) goes into the sidecar, so a file explains itself. The set is
checked before any rendering (`frame_paths`), built in memory, then written file by file, each
whole or not at all (outputs.write_atomic); the PNG and its sidecar go last, so a set whose
sidecar exists is complete.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import numpy as np

from ..errors import FovrayError
from ..outputs import json_bytes, npy_bytes, png_bytes, write_atomic
from ..render.frame import AOV_DOCS

AOV_FORMATS = ("npy", "exr")

AOV_NOTE = ("display-layout AOVs take the nearest buffer texel under foveation; `lp` files hold the "
            "buffer as traced (log-polar, or the display grid at full resolution). EXR: one file per "
            "frame, <stem>.exr (display) and <stem>.lp.exr (buffer), float32 channels named as in 'exr'; "
            "R, G, B always hold the linear colour")


def check_format(fmt: str) -> str:
    if fmt not in AOV_FORMATS:
        raise FovrayError(f"aov format {fmt!r} is unknown: allowed {', '.join(AOV_FORMATS)}")
    if fmt == "exr":
        try:
            import OpenEXR  # noqa: F401
        except ImportError:
            raise FovrayError("aov format 'exr' needs the OpenEXR bindings: pip install 'fovray[exr]'") from None
    return fmt


def check_aovs(aovs) -> tuple[str, ...]:
    aovs = tuple(dict.fromkeys(aovs))
    for name in aovs:
        if name not in AOV_DOCS:
            raise FovrayError(f"AOV {name!r} is unknown: allowed {', '.join(AOV_DOCS)}")
    return aovs


def frame_paths(out, aovs=(), foveated: bool = True, fmt: str = "npy") -> list[Path]:
    """Every file `write_frame` writes for these options, in writing order, PNG and sidecar last."""
    out = Path(out)
    if out.suffix.lower() != ".png":
        raise FovrayError(f"output {str(out)!r} must end in .png")
    aovs = check_aovs(aovs)
    stem = out.with_suffix("")
    layouts = ("", ".lp") if foveated else ("",)
    if fmt == "exr":
        paths = [Path(f"{stem}{lay}.exr") for lay in (layouts if aovs else ("",))]
    else:
        paths = [Path(f"{stem}{lay}.{n}.npy") for n in aovs for lay in layouts]
    return paths + [out, out.with_suffix(".json")]


def exr_bytes(layers: dict[str, np.ndarray]) -> bytes:
    """{channel name: (H, W) array} -> an OpenEXR file (float32 channels, ZIP compressed)."""
    import OpenEXR

    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    channels = {k: np.ascontiguousarray(v, dtype=np.float32) for k, v in layers.items()}
    with tempfile.TemporaryDirectory(prefix="fovray-exr-") as tmp:  # the bindings write to a path
        p = os.path.join(tmp, "frame.exr")
        with OpenEXR.File(header, channels) as f:
            f.write(p)
        return Path(p).read_bytes()


def exr_layers(get, aovs) -> dict[str, np.ndarray]:
    """Channels of one EXR: the linear colour as R, G, B and each AOV under its names."""
    layers = {}
    for name in ("color",) + tuple(a for a in aovs if a != "color"):
        a = np.asarray(get(name))
        for k, ch in enumerate(AOV_DOCS[name]["exr"]):
            layers[ch] = a[..., k]
    return layers


def aovs_sidecar(aovs, fmt: str) -> dict:
    return {"format": fmt, "written": list(aovs), "note": AOV_NOTE,
            "layers": {n: AOV_DOCS[n] for n in (aovs or (("color",) if fmt == "exr" else ()))}}


def write_frame(frame, out, aovs=(), fmt: str = "npy", protect=(), sidecar_extra: dict | None = None) -> list[Path]:
    """Write the frame's files (see frame_paths); returns their paths."""
    from ..options import check_not_input

    aovs = check_aovs(aovs)
    foveated = frame.renderer.foveation.enabled
    paths = frame_paths(out, aovs, foveated, fmt)
    check_not_input(paths, protect)
    data = []
    if fmt == "exr":
        data.append(exr_bytes(exr_layers(frame.aov, aovs)))
        if foveated and aovs:
            data.append(exr_bytes(exr_layers(frame.lp_aov, aovs)))
    else:
        for name in aovs:
            data.append(npy_bytes(frame.aov(name)))
            if foveated:
                data.append(npy_bytes(frame.lp_aov(name)))
    side = frame.sidecar()
    side.update(sidecar_extra or {})
    data += [png_bytes(frame.image), json_bytes(side)]
    for p, d in zip(paths, data, strict=True):
        write_atomic(p, d)
    return paths
