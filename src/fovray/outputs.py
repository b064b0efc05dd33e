"""Writing results: every file whole or not at all (temp file beside it, then an atomic rename)."""

from __future__ import annotations

import io
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from .errors import FovrayError

def _umask() -> int:
    mask = os.umask(0o022)  # the umask can only be read by setting it: restore it at once
    os.umask(mask)
    return mask


TEMP_STEM = 64  # characters of an output's name its temp file keeps
NAME_MAX = 255  # bytes in one file name (ext4, APFS, NTFS)


def check_output_files(paths, flag: str = "--out") -> None:
    """Every file of an output set can be written as a file: none is a folder and every name fits
    the file system, checked before the first is written (a set is written whole or not at all)."""
    for p in paths:
        p = Path(p)
        if len(os.fsencode(p.name)) > NAME_MAX:
            raise FovrayError(f"output {p.name[:40]!r}... is not usable: its name is {len(os.fsencode(p.name))} "
                              f"bytes; allowed at most {NAME_MAX} (choose a shorter {flag})")
        if p.is_dir():
            raise FovrayError(f"output {str(p)!r} is a folder: allowed a file name (choose another {flag})")


def write_atomic(path: Path, data: bytes) -> None:
    from .interrupts import check

    check()  # a Ctrl-C swallowed on the way still stops every output
    path = Path(path)
    # the temp name is the output's, cut short: an output name near the 255-byte limit stays legal
    try:
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name[:TEMP_STEM]}.", suffix=".tmp")
    except OSError as exc:  # named by the user's path: the temporary name is ours, not theirs
        raise OSError(exc.errno, exc.strerror, str(path)) from None
    try:
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes a private 0600 file: give the output the usual mode
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException as exc:
        if os.path.exists(tmp):
            os.unlink(tmp)
        if isinstance(exc, OSError) and exc.filename == tmp:
            raise OSError(exc.errno, exc.strerror, str(path)) from None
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
