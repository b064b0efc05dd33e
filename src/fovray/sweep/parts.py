"""Rows on disk as they finish: one Parquet part per task, the merged `rows.parquet` at the end.

A part is written whole (temp file, rename), so a part that exists is a finished task: `--resume`
skips it. A reference task also leaves `<key>.ref.npz`, its frame's image and header, which the
settings still to run need; it is written before the part, so a part never lacks it.

Each file carries a digest of its content, and one that does not match (hand-edited, or from
another program) counts as unreadable: its task runs again. A resumed sweep never takes a row it
did not write itself (a null label or a NaN time would otherwise reach the results).
"""

from __future__ import annotations

import hashlib
import io
import json
from pathlib import Path

import numpy as np

from ..errors import FovrayError
from ..outputs import write_atomic
from .settings import csv_columns

PART_SUFFIX = ".parquet"
REF_SUFFIX = ".ref.npz"
_STR = {"task", "group", "scene", "label", "method", "map", "shape", "filter", "alpha_source"}
_BOOL = {"foveated", "inset"}
_INT = {"buffer_w", "buffer_h", "rays_primary", "rays_shadow"}
_CURVES = ("rmse", "rmse_left", "rmse_right")  # error_vs_eccentricity, one list column each: ecc_<name>
INSTALL = "pip install 'fovray[cluster]'"


def have_pyarrow() -> bool:
    try:
        import pyarrow  # noqa: F401
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        return False
    return True


def schema():
    """The table's columns with fixed types, so parts with empty values still concatenate."""
    import pyarrow as pa

    def kind(c):
        return pa.string() if c in _STR else pa.bool_() if c in _BOOL else pa.int64() if c in _INT else pa.float64()

    fields = [pa.field(c, kind(c)) for c in csv_columns()]
    return pa.schema(fields + [pa.field(f"ecc_{n}", pa.list_(pa.float64())) for n in _CURVES])


def record(row: dict) -> dict:
    """A row -> its flat Parquet record (the eccentricity curve as three list columns)."""
    out = {c: row.get(c) for c in csv_columns()}
    for n in _CURVES:
        out[f"ecc_{n}"] = [float(v) for v in row["error_vs_eccentricity"][n]]
    return out


def row_of(rec: dict) -> dict:
    """The inverse of `record`."""
    row = {c: rec[c] for c in csv_columns()}
    row["error_vs_eccentricity"] = {n: list(rec[f"ecc_{n}"]) for n in _CURVES}
    return row


_DIGEST = b"fovray_digest"


def _digest(*parts: bytes) -> str:
    h = hashlib.sha256()
    for p in parts:
        h.update(len(p).to_bytes(8, "little") + p)
    return h.hexdigest()


def _records_digest(records: list[dict]) -> str:
    return _digest(json.dumps(records, sort_keys=True).encode())


def _ref_digest(meta: bytes, image: np.ndarray) -> bytes:
    return _digest(meta, image.tobytes(), str((image.shape, image.dtype.str)).encode()).encode()


def table_bytes(rows: list[dict]) -> bytes:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pylist([record(r) for r in rows], schema=schema())
    table = table.replace_schema_metadata({_DIGEST: _records_digest(table.to_pylist()).encode()})
    buf = io.BytesIO()
    pq.write_table(table, buf)
    return buf.getvalue()


def read_table(path) -> list[dict]:
    """Rows of a parts file or of rows.parquet; ValueError for one whose digest does not match."""
    import pyarrow.parquet as pq

    stored = (pq.read_schema(path).metadata or {}).get(_DIGEST)
    records = pq.read_table(path, schema=schema()).to_pylist()
    if stored is None or stored.decode() != _records_digest(records):
        raise ValueError(f"{path}: not a table this sweep wrote (its digest does not match)")
    return [row_of(rec) for rec in records]


def write_part(parts: Path, result: dict) -> None:
    """A finished task's row (and a reference's payload) into the parts folder, each file whole."""
    key = result["key"]
    if "ref" in result:
        ref = result["ref"]
        meta = json.dumps({k: ref[k] for k in ("gaze_n", "gaze_px", "fov", "full_ms", "header")}).encode()
        image = np.ascontiguousarray(ref["image"])
        buf = io.BytesIO()
        np.savez(buf, image=image, meta=np.frombuffer(meta, np.uint8),
                 digest=np.frombuffer(_ref_digest(meta, image), np.uint8))
        write_atomic(parts / f"{key}{REF_SUFFIX}", buf.getvalue())
    write_atomic(parts / f"{key}{PART_SUFFIX}", table_bytes([result["row"]]))


def _read_ref(path: Path) -> dict:
    with np.load(path, allow_pickle=False) as z:
        meta, image, digest = z["meta"].tobytes(), np.ascontiguousarray(z["image"]), z["digest"].tobytes()
    if digest != _ref_digest(meta, image):
        raise ValueError(f"{path}: not a reference this sweep wrote (its digest does not match)")
    return {"image": image, **json.loads(meta.decode())}


def read_parts(parts: Path, tasks) -> tuple[dict, dict]:
    """-> ({key: row}, {key: reference payload}) of the finished tasks among `tasks`. A part that
    does not read back (not ours, cut short by a full disk) counts as not finished."""
    rows, refs = {}, {}
    for t in tasks:
        p = parts / f"{t.key}{PART_SUFFIX}"
        if not p.is_file():
            continue
        try:
            got = read_table(p)
            if t.is_reference:
                refs[t.key] = _read_ref(parts / f"{t.key}{REF_SUFFIX}")
        except Exception:  # any unreadable part: run its task again
            continue
        if len(got) == 1 and got[0]["task"] == t.key:
            rows[t.key] = got[0]
    return rows, refs


def prune_parts(parts: Path, keys) -> None:
    """Remove parts of tasks outside this sweep (an earlier sweep's, resumed with other settings)."""
    keep = {f"{k}{s}" for k in keys for s in (PART_SUFFIX, REF_SUFFIX)}
    for p in parts.iterdir():
        if p.name not in keep and (p.name.endswith(PART_SUFFIX) or p.name.endswith(REF_SUFFIX)):
            p.unlink()


def require_pyarrow(what: str) -> None:
    if not have_pyarrow():
        raise FovrayError(f"{what} needs pyarrow, which is not installed: {INSTALL}")

