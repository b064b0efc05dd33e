"""The viewer's frame loop without a window: ViewerState + Renderer -> one stereo frame per step,
and the present kernel that turns the frame's buffers into the RGBA8 image the window shows.

The present kernel writes rows bottom-up (OpenGL's texture order), so the same launch can target a
host array (CPU: uploaded with glTexSubImage2D) or a GL pixel buffer mapped into CUDA (GPU: no host
round trip, see window.py). Views other than 'final' read the frame's G-buffer directly:

  final         the display buffer as rendered (what `fovray render` writes)
  logpolar      each eye's shaded buffer (log-polar: radius u across, angle v down) stretched over its half
  depth         distance along the ray, d_ref / (d_ref + d) as grey; misses dark blue, off-lens black
  normal        0.5 + 0.5 n; misses as above
  eccentricity  the final frame with the fovea (FOVEA_DEG) tinted green and rings every 10 degrees
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import warp as wp

from ..errors import FovrayError
from ..outputs import png_bytes, write_atomic
from ..display.pinhole import wp_pixel_to_tangent
from ..render.aovs import display_texel
from ..display.transform import DisplayTransform, encode_display
from ..render.inverse import display_source
from ..render.structs import MODE_LOGPOLAR, OPAQUE, EyeCamera, MapParams, TemporalParams, map_params
from ..render.texels import in_inset, inset_pixel_of
from ..render import FOVEA_DEG
from .state import VIEWS

VIEW_FINAL, VIEW_LOGPOLAR, VIEW_DEPTH, VIEW_NORMAL, VIEW_ECC = (wp.constant(i) for i in range(5))
VIEW_IDS = {name: i for i, name in enumerate(VIEWS)}


@wp.struct
class TexelLookup:
    """What both viewer kernels need to find the texel a display point shows (display_texel)."""

    eyes: wp.array(dtype=EyeCamera)  # (2,) of the last frame
    map: MapParams  # the map's constants (the plan's)
    temporal: wp.array(dtype=TemporalParams)  # (1,) of the last frame
    mode: int  # MODE_LOGPOLAR or MODE_CARTESIAN
    cols: int  # buffer texels per eye, across
    rows: int


@dataclass(frozen=True)
class RendererView:
    """What the viewer needs of the renderer beyond its public API, in one place: the per-eye
    parameters on the device and the buffer layout (lookup), the fitted alpha and the G-buffer
    arrays."""

    lookup: TexelLookup
    alpha: float | None  # the kernel alpha fitted to the MAR model, None when not fitted
    buffers: dict  # name -> device array: display, color, depth, normal, material, position


def _renderer_view(r, complete: bool = False) -> RendererView:
    """What the viewer's kernels read of the last frame, through the renderer's public API.
    `complete`: the log-polar G-buffer is read, so the texels under the inset get theirs first."""
    if complete:
        r.complete_buffers()
    names = ("display", "color", "depth", "normal", "material", "position", "inset_position", "inset_material")
    p = r.plan
    lk = TexelLookup()
    lk.eyes, lk.map, lk.temporal = r.eye_params, map_params(p), r.temporal_params
    lk.mode, lk.cols, lk.rows = p.mode, p.cols, p.rows
    return RendererView(lk, p.alpha if p.mar_fit is not None else None, {n: r.read_buffer(n) for n in names})


@wp.func
def unpack_rgb(p: wp.uint32):
    """RGBA8 -> (r, g, b) in 0..1, still sRGB-encoded."""
    m = wp.uint32(255)
    return wp.vec3(float(p & m), float((p >> wp.uint32(8)) & m), float((p >> wp.uint32(16)) & m)) / 255.0


@wp.func
def pack_encoded(c: wp.vec3):
    """(r, g, b) already in display encoding, 0..1 -> RGBA8 (no sRGB curve)."""
    r = wp.uint32(wp.clamp(c[0], 0.0, 1.0) * 255.0 + 0.5)
    g = wp.uint32(wp.clamp(c[1], 0.0, 1.0) * 255.0 + 0.5)
    b = wp.uint32(wp.clamp(c[2], 0.0, 1.0) * 255.0 + 0.5)
    return r | (g << wp.uint32(8)) | (b << wp.uint32(16)) | OPAQUE


@wp.func
def view_dir(e: EyeCamera, x: float, y: float):
    """Camera-space unit direction through display point (x, y) (z forward)."""
    t = wp_pixel_to_tangent(x, y, e.cx, e.cy, e.inv_fx, e.inv_fy)
    return wp.normalize(wp.vec3(t[0], t[1], 1.0))


@wp.kernel(enable_backward=False)
def present(view: int, lk: TexelLookup, width: int, height: int, display: wp.array2d(dtype=wp.uint32),
            color: wp.array2d(dtype=wp.vec3), depth: wp.array2d(dtype=float), normal: wp.array2d(dtype=wp.vec3),
            material: wp.array2d(dtype=wp.int32), depth_ref: float, fovea_deg: float, xf: DisplayTransform,
            out: wp.array2d(dtype=wp.uint32)):
    row, c = wp.tid()
    dst = height - 1 - row  # OpenGL textures start at the bottom row
    if view == VIEW_FINAL:
        out[dst, c] = display[row, c]
        return
    eye = c / width
    e = lk.eyes[eye]
    x = float(c - eye * width) + 0.5
    y = float(row) + 0.5
    if view == VIEW_LOGPOLAR:
        i = wp.min(int(x * float(lk.cols) / float(width)), lk.cols - 1)
        j = wp.min(int(y * float(lk.rows) / float(height)), lk.rows - 1)
        out[dst, c] = encode_display(color[j, eye * lk.cols + i], xf)
        return
    q = display_source(x, y, e, lk.map)  # the lens: the point of the undistorted image this pixel shows
    if view == VIEW_ECC:
        base = unpack_rgb(display[row, c])
        ecc = wp.degrees(wp.acos(wp.clamp(wp.dot(view_dir(e, q[0], q[1]), view_dir(e, e.gaze[0], e.gaze[1])), -1.0, 1.0)))
        px_deg = wp.degrees(wp.atan(e.inv_fy))  # one pixel's angle on the axis: rings ~1 px wide
        ring = wp.mod(ecc, 10.0)
        rgb = base * 0.8
        if ecc < fovea_deg:
            rgb = base * 0.6 + wp.vec3(0.1, 0.9, 0.3) * 0.4
        if wp.abs(ecc - fovea_deg) < 0.6 * px_deg:
            rgb = wp.vec3(0.2, 1.0, 0.3)
        elif wp.min(ring, 10.0 - ring) < 0.6 * px_deg:
            rgb = wp.vec3(1.0, 0.85, 0.1)
        out[dst, c] = pack_encoded(rgb)
        return
    t = display_texel(lk.mode, e, lk.map, lk.temporal[0], eye, x, y, lk.cols, lk.rows)
    if t[0] < 0:
        out[dst, c] = OPAQUE
        return
    if material[t[0], t[1]] < 0:
        out[dst, c] = pack_encoded(wp.vec3(0.05, 0.05, 0.2))
        return
    if view == VIEW_DEPTH:
        g = depth_ref / (depth_ref + wp.max(depth[t[0], t[1]], 0.0))
        out[dst, c] = pack_encoded(wp.vec3(g, g, g))
    else:
        out[dst, c] = pack_encoded(normal[t[0], t[1]] * 0.5 + wp.vec3(0.5, 0.5, 0.5))


@wp.kernel(enable_backward=False)
def pick_point(lk: TexelLookup, eye: int, x: float, y: float, position: wp.array2d(dtype=wp.vec3),
               material: wp.array2d(dtype=wp.int32), inset_position: wp.array2d(dtype=wp.vec3),
               inset_material: wp.array2d(dtype=wp.int32), out: wp.array(dtype=wp.vec4)):
    """The world point seen at display point (x, y) of one eye (w = 1), or w = -1 for none: inside
    the inset radius the inset's own pixel, as the image and the AOVs show it (the annular buffer's
    nearest texel there lies at r0, a few pixels off)."""
    e = lk.eyes[eye]
    out[0] = wp.vec4(0.0, 0.0, 0.0, -1.0)
    q = display_source(x, y, e, lk.map)
    if lk.mode == MODE_LOGPOLAR and in_inset(e, q):
        i = inset_pixel_of(e, eye, q, inset_material.shape[0])
        if inset_material[i[0], i[1]] >= 0:
            p = inset_position[i[0], i[1]]
            out[0] = wp.vec4(p[0], p[1], p[2], 1.0)
        return
    t = display_texel(lk.mode, e, lk.map, lk.temporal[0], eye, x, y, lk.cols, lk.rows)
    if t[0] >= 0 and material[t[0], t[1]] >= 0:
        p = position[t[0], t[1]]
        out[0] = wp.vec4(p[0], p[1], p[2], 1.0)


class ViewerCore:
    """Renders the state's frame each `step` and presents the chosen view into an RGBA8 array."""

    def __init__(self, renderer, state, shots_dir: str | Path = ".", protect: tuple = ()):
        self.r = renderer
        self.state = state
        self.device = renderer.device
        self.shots_dir = Path(shots_dir)
        self.protect = protect
        self.out = wp.zeros((renderer.height, 2 * renderer.width), dtype=wp.uint32, device=self.device)
        self._pick = wp.zeros(1, dtype=wp.vec4, device=self.device)
        lo, hi = renderer.scene.bounds
        self.depth_ref = 0.25 * (float(np.linalg.norm(hi - lo)) or 1.0)
        self.frame = None
        self.frames = 0
        self.timings: dict[str, float] = {}  # per pass, from the last profiled frame
        self.rays: dict[str, int] = {}
        self.render_ms: list[float] = []  # wall time of each step's render call
        self.shots: list[Path] = []
        self._fov_applied = None

    def apply(self) -> None:
        """Push the state's knobs into the renderer (buffers change only when their size does)."""
        st, r = self.state, self.r
        if st.foveation is not self._fov_applied:  # frozen: a changed knob is a new Foveation
            r.set_foveation(st.foveation)
            self._fov_applied = st.foveation
            st.fitted_alpha = _renderer_view(r).alpha
        if r.ipd != st.ipd:
            r.set_ipd(st.ipd)

    def step(self, now: float | None = None):
        """One viewer frame at time `now` (seconds; default the wall clock): fly, gaze, render."""
        st = self.state
        now = time.perf_counter() if now is None else float(now)
        if st.pick_pending:
            self.pick()  # from the buffers of the frame on screen, before they are overwritten
        st.update(now)
        self.apply()
        eyes = self.r.eyes_for(st.head)
        g = st.gaze_at(now, eyes)
        profile = st.profile_every > 0 and self.frames % st.profile_every == 0
        t0 = time.perf_counter()
        frame = self.r.render(head=st.head, gaze=(tuple(g[0]), tuple(g[1])), profile=profile)
        if profile:
            self.timings = dict(frame.timings_ms)
            self.rays = dict(frame.rays)
        self.render_ms.append((time.perf_counter() - t0) * 1e3)
        self.frame = frame
        self.frames += 1
        if st.screenshot_pending:
            st.screenshot_pending = False
            self.screenshot()
        return frame

    def present(self, out: wp.array | None = None) -> wp.array:
        """Write the state's view of the last frame into `out` ((H, 2W) uint32 on the renderer's
        device, bottom row first); default the core's own array."""
        out = self.out if out is None else out
        r = self.r
        v = _renderer_view(r, complete=self.state.view in ("depth", "normal"))  # they read the G-buffer
        b = v.buffers
        wp.launch(present, dim=(r.height, 2 * r.width), device=self.device,
                  inputs=[VIEW_IDS[self.state.view], v.lookup, r.width, r.height,
                          b["display"], b["color"], b["depth"], b["normal"], b["material"], self.depth_ref,
                          FOVEA_DEG, r.ctx.display],
                  outputs=[out])
        return out

    def presented_image(self) -> np.ndarray:
        """(H, 2W, 3) uint8, top row first: what the window shows (for tests and screenshots)."""
        rgba = self.present().numpy().view(np.uint8).reshape(self.r.height, 2 * self.r.width, 4)
        return np.ascontiguousarray(rgba[::-1, :, :3])

    def pick(self) -> None:
        """Answer the state's F request: the world point under the mouse in the frame on screen."""
        st, r = self.state, self.r
        hit = None
        if self.frame is not None and st.mouse_px is not None:
            eye, x, y = st.mouse_px
            v = _renderer_view(r, complete=True)
            wp.launch(pick_point, dim=1, device=self.device,
                      inputs=[v.lookup, int(eye), float(x), float(y),
                              v.buffers["position"], v.buffers["material"], v.buffers["inset_position"],
                              v.buffers["inset_material"]],
                      outputs=[self._pick])
            p = self._pick.numpy()[0]
            hit = p[:3].astype(float) if p[3] > 0 else None
        st.picked(hit)

    def screenshot(self) -> list[Path]:
        """Save the frame just rendered: PNG + JSON sidecar (Frame.save), and the view shown if it is
        not the final frame. Numbered files in the shots folder, never overwriting."""
        n = 1
        while any(self.shots_dir.glob(f"fovray-view-{n:04d}.*")):  # the PNG, its sidecar or a view
            n += 1
        path = self.shots_dir / f"fovray-view-{n:04d}.png"
        try:
            written = self.frame.save(path, protect=self.protect)
        except (OSError, FovrayError) as exc:
            self.state.say(f"screenshot failed: {exc}")
            return []
        if self.state.view != "final":
            extra = self.shots_dir / f"fovray-view-{n:04d}.{self.state.view}.png"
            try:
                write_atomic(extra, png_bytes(self.presented_image()))
            except OSError as exc:
                self.state.say(f"screenshot view failed: {exc}")
            else:
                written.append(extra)
        self.shots += written
        self.state.say(f"saved {path}")
        return written

    def hud_text(self, fps: float | None = None, extra: str = "") -> str:
        r = self.r
        t = self.timings
        passes = " ".join(f"{k} {v:.2f}" for k, v in t.items() if k != "frame")
        rays = self.rays
        ray_txt = (f"{rays['primary']:,} primary + {rays['shadow']:,} shadow rays per frame"
                   if rays and rays.get("primary") is not None else "rays: not counted")
        head = (f"{fps:.1f} fps | " if fps else "") + (
            f"frame {t['frame']:.2f} ms ({passes})" if t else "frame: -") + f" on {r.device}"
        msg = self.state.message if self.state.t is not None and self.state.t - self.state.message_t < 3.0 else ""
        return "\n".join(x for x in (head + f" | {2 * r.width}x{r.height}" + extra, ray_txt,
                                     self.state.knobs_text(self.buffer_size()), msg) if x)

    def buffer_size(self) -> tuple[int, int]:
        """The renderer's buffer per eye (texels; the display size at full resolution)."""
        lk = _renderer_view(self.r).lookup
        return lk.cols, lk.rows

    def summary(self) -> str:
        ms = self.render_ms[1:] or self.render_ms  # the first frame compiles
        mean = sum(ms) / len(ms) if ms else float("nan")
        shots = f"; screenshots: {', '.join(map(str, self.shots))}" if self.shots else ""
        return (f"fovray: viewer: {self.frames} frames of {2 * self.r.width}x{self.r.height} on {self.device}, "
                f"render {mean:.2f} ms/frame (mean wall time){shots}")

