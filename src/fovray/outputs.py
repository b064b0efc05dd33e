"""Writing results: every file whole or not at all (temp file beside it, then an atomic rename)."""

from __future__ import annotations

import io
import json
import os
import tempfile
from pathlib import Path

import numpy as np

def _umask() -> int:
    mask = os.umask(0o022)  # the umask can only be read by setting it: restore it at once
    os.umask(mask)
    return mask


def write_atomic(path: Path, data: bytes) -> None:
    from .interrupts import check

    check()  # a Ctrl-C swallowed on the way still stops every output
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes a private 0600 file: give the output the usual mode
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def png_bytes(image: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(image).save(buf, format="PNG")
    return buf.getvalue()


def npy_bytes(array: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, array)
    return buf.getvalue()


def json_bytes(doc) -> bytes:
    return json.dumps(doc, indent=1, default=_json_default).encode()


def _json_default(o):
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(type(o))
