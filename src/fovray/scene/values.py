"""Shared validation helpers for the scene loaders: numbers, vectors, limits and one-line messages.

The limits keep every value a file can carry finite once the renderer converts it to float32:
a coordinate of 1e12 m still leaves the bounds' diagonal squared (what point-light falloff and
the ray epsilon are derived from) some ten orders of magnitude below float32's maximum.
"""

from __future__ import annotations

import json
import math
import sys

import numpy as np

from ..errors import FovrayError

MAX_COORD = 1e12  # metres: |x| of any vertex, camera, light or gaze position
MAX_INTENSITY = 1e30  # light intensity, per channel
MIN_DIRECTION = 1e-6  # length below which a direction (up, light direction) is refused
MIN_VFOV_DEG, MAX_VFOV_DEG = 1e-3, 180.0 - 1e-3
MIN_ASPECT, MAX_ASPECT = 1e-3, 1e3
MAX_UV = 1e6  # |u|, |v|: textures repeat, but the texel index must stay an int32 in float32


def is_number(x) -> bool:
    """A finite int or float (not bool), of any size Python allows."""
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return False
    try:
        return math.isfinite(x)
    except OverflowError:  # an int too large for a float
        return False


def is_index(x, n: int) -> bool:
    """An int (not bool) in 0..n-1."""
    return isinstance(x, int) and not isinstance(x, bool) and 0 <= x < n


def short(v, n: int = 60) -> str:
    """repr(v) on one line, cut to n characters (huge ints included)."""
    try:
        s = repr(v)
    except ValueError:  # int repr beyond Python's digit limit
        s = f"<int of about {int(v.bit_length() * 0.30103)} digits>" if isinstance(v, int) else f"<{type(v).__name__}>"
    s = " ".join(s.split())
    return s if len(s) <= n else s[: n - 3] + "..."


def one_line(e: BaseException) -> str:
    msg = " ".join(str(e).split()) or type(e).__name__
    if len(msg) > 200:
        msg = msg[:197] + "..."
    return f"{type(e).__name__}: {msg}" if not msg.startswith(type(e).__name__) else msg


def t3(v) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def numbers(v, n: int, what: str) -> tuple[float, ...]:
    """Exactly n finite numbers as floats; FovrayError naming `what` and the value otherwise."""
    if not (isinstance(v, (list, tuple)) and len(v) == n and all(is_number(x) for x in v)):
        raise FovrayError(f"{what} must be {n} finite numbers, got {short(v)}")
    try:
        return tuple(float(x) for x in v)
    except OverflowError:
        raise FovrayError(f"{what} must be {n} finite numbers, got {short(v)}") from None


def vec3(v, what: str, nonzero: bool = False) -> tuple[float, float, float]:
    """3 finite numbers; with `nonzero`, also a usable direction (length >= MIN_DIRECTION)."""
    t = numbers(v, 3, what)
    if nonzero:
        if not any(t):
            raise FovrayError(f"{what} must be a non-zero vector, got {short(v)}")
        if direction_length(t) < MIN_DIRECTION:
            raise FovrayError(f"{what} {short(v)} is not usable: allowed a direction of length >= {MIN_DIRECTION:g}")
    return t


def position3(v, what: str) -> tuple[float, float, float]:
    """3 finite numbers within +-MAX_COORD."""
    t = numbers(v, 3, what)
    if max(abs(x) for x in t) > MAX_COORD:
        raise FovrayError(f"{what} {short(v)} is not usable: allowed coordinates within +-{MAX_COORD:g} m")
    return t


def intensity3(v, what: str) -> tuple[float, float, float]:
    """3 finite, non-negative numbers up to MAX_INTENSITY."""
    t = numbers(v, 3, what)
    if min(t) < 0:
        raise FovrayError(f"{what} must be non-negative, got {list(t)}")
    if max(t) > MAX_INTENSITY:
        raise FovrayError(f"{what} {short(v)} is not usable: allowed 0 .. {MAX_INTENSITY:g} per channel")
    return t


def direction_length(v) -> float:
    """|v| without overflow or underflow: scaled by its largest component first."""
    a = np.asarray(v, np.float64)
    m = float(np.max(np.abs(a))) if a.size else 0.0
    if not math.isfinite(m) or m == 0.0:
        return 0.0 if m == 0.0 else math.inf
    with np.errstate(under="ignore"):
        return m * float(np.linalg.norm(a / m))


def unit3(v, what: str, rows: bool = False) -> tuple[float, float, float]:
    """v / |v| computed without under/overflow; FovrayError if v is not a usable direction.

    Where the plain norm is fine the arithmetic is the historical one, bit for bit: the 1-D
    `v / norm(v)`, or with `rows` that of normalize_rows (which sums differently)."""
    a = np.asarray(v, np.float64).reshape(-1)
    ln = direction_length(a) if a.size == 3 else 0.0
    if not (math.isfinite(ln) and ln >= MIN_DIRECTION):
        raise FovrayError(f"{what} {short(a.tolist())} is not usable: allowed a finite direction of length >= {MIN_DIRECTION:g}")
    if not rows:
        with np.errstate(over="ignore", under="ignore"):
            n = float(np.linalg.norm(a))
        if math.isfinite(n) and n > 1e-20:
            return t3(a / n)
    return t3(normalize_rows(a[None])[0])


def normalize_rows(n: np.ndarray, fallback=(0.0, 1.0, 0.0)) -> np.ndarray:
    """Unit rows; rows of zero/NaN/inf get `fallback`.

    Rows whose plain norm under- or overflows (subnormal or ~1e155+ components) are scaled by their
    largest component first; the others take the plain n / |n|, bit for bit as before.
    """
    n = np.asarray(n, np.float64)
    with np.errstate(invalid="ignore", over="ignore", divide="ignore", under="ignore"):
        ln = np.linalg.norm(n, axis=1, keepdims=True)
        ok = np.isfinite(ln) & (ln > 1e-20)
        out = np.where(ok, n / np.where(ok, ln, 1.0), np.asarray(fallback))
        redo = ~ok[:, 0]
        if redo.any():
            s = n[redo]
            m = np.max(np.abs(s), axis=1, keepdims=True)
            ok_m = np.isfinite(m) & (m > 0)
            s = s / np.where(ok_m, m, 1.0)
            ls = np.linalg.norm(s, axis=1, keepdims=True)
            ok_s = ok_m & np.isfinite(ls) & (ls > 0)
            out[redo] = np.where(ok_s, s / np.where(ok_s, ls, 1.0), np.asarray(fallback))
        return out


def vfov_deg(v, what: str) -> float:
    if not is_number(v) or not MIN_VFOV_DEG <= v <= MAX_VFOV_DEG:
        raise FovrayError(
            f"{what} must be a number in (0, 180) degrees, got {short(v)}: allowed {MIN_VFOV_DEG:g} .. {MAX_VFOV_DEG:g}"
        )
    return float(v)


def aspect(v, what: str) -> float:
    if not is_number(v) or not MIN_ASPECT <= v <= MAX_ASPECT:
        raise FovrayError(
            f"{what} must be a positive number (width / height) or null, got {short(v)}: allowed {MIN_ASPECT:g} .. {MAX_ASPECT:g}"
        )
    return float(v)


def check_keys(d: dict, allowed, what: str) -> None:
    """FovrayError naming the first key of `d` not in `allowed`, and the allowed ones."""
    for k in d:
        if k not in allowed:
            raise FovrayError(f"{what}: key {short(k)} is not usable: allowed {', '.join(allowed)}")


def parse_json(data: bytes, where: str):
    """json.loads with every failure (bad UTF-8, syntax, nesting, digit limits) as one FovrayError."""
    try:
        return json.loads(data.decode("utf-8"))
    except RecursionError:
        raise FovrayError(f"cannot parse {where}: JSON nested too deeply") from None
    except (UnicodeDecodeError, ValueError) as e:
        if "integer string conversion" in str(e):  # Python's digit limit; its advice is for programmers
            raise FovrayError(f"cannot parse {where}: an integer of more than {sys.get_int_max_str_digits()} digits is not usable") from None
        raise FovrayError(f"cannot parse {where}: {one_line(e)}") from None


def scene_warning(msg: str) -> None:
    """One line on stderr for a file feature fovray does not honour (never a silent wrong image)."""
    import sys

    print(f"fovray: warning: {msg}", file=sys.stderr)
