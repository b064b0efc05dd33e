"""The viewer's state: every knob, the gaze modes, the fly camera's pose and the key table. No
window and no renderer in it, so all of it is testable headless.

Keys are named as pyglet names them (`pyglet.window.key.symbol_string`): 'W', 'BRACKETLEFT', '_1'.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..display.camera import HeadPose
from ..errors import FovrayError
from .fly import copy_head, fly, turn
from .gaze import GazeTrace
from .gaze_modes import GAZE_MODES, LATENCY_STEPS_MS, SMOOTHING_STEPS_MS, GazeModes  # noqa: F401

VIEWS = ("final", "logpolar", "depth", "normal", "eccentricity")
LENSES = ("none", "cardboard-v1", "dk1")
LAYOUTS = ("stereo", "left", "right")

RATIO_STEP, RATIO_MIN, RATIO_MAX = 1.25, 0.01, 1.0
ALPHA_STEP, ALPHA_MIN, ALPHA_MAX = 0.25, 1.0, 16.0
IPD_STEP, IPD_MIN, IPD_MAX = 0.002, 0.0, 0.5
BLUR_STEP, BLUR_MIN, BLUR_MAX = 0.5, 0.0, 8.0
TURN_DEG_PER_PX = 0.2  # mouse drag
FAST = 4.0  # Shift while flying

MOVE_KEYS = {  # key -> (forward, right, up)
    "W": (1, 0, 0), "S": (-1, 0, 0), "D": (0, 1, 0), "A": (0, -1, 0), "E": (0, 0, 1), "Q": (0, 0, -1),
}


@dataclass(frozen=True)
class Binding:
    key: str  # pyglet symbol name
    method: str  # ViewerState method, called with args
    args: tuple = ()
    help: str = ""
    shift: bool | None = None  # None: either; True/False: must (not) be held
    ctrl: bool = False


# One table: key handling, the help overlay and `fovray view --help` all read it.
BINDINGS: tuple[Binding, ...] = (
    Binding("BRACKETLEFT", "step_ratio", (-1,), "ratio down (fewer rays)"),
    Binding("BRACKETRIGHT", "step_ratio", (1,), "ratio up"),
    Binding("SEMICOLON", "step_alpha", (-1,), "alpha down"),
    Binding("APOSTROPHE", "step_alpha", (1,), "alpha up"),
    Binding("M", "set_alpha_mar", (), "alpha = 'mar' (fit to the acuity model)"),
    Binding("COMMA", "step_ipd", (-1,), "IPD down 2 mm"),
    Binding("PERIOD", "step_ipd", (1,), "IPD up 2 mm"),
    Binding("MINUS", "step_blur", (-1,), "periphery blur down"),
    Binding("EQUAL", "step_blur", (1,), "periphery blur up"),
    Binding("L", "cycle_lens", (), "lens preset: none / cardboard-v1 / dk1"),
    Binding("SPACE", "toggle_foveation", (), "foveation on/off (A/B against full resolution)"),
    Binding("N", "toggle_inset", (), "foveal inset on/off (one ray per pixel where texels are denser)"),
    Binding("TAB", "cycle_layout", (), "stereo / left eye / right eye"),
    Binding("_1", "set_view", ("final",), "show the final frame"),
    Binding("_2", "set_view", ("logpolar",), "show the log-polar colour buffer"),
    Binding("_3", "set_view", ("depth",), "show depth"),
    Binding("_4", "set_view", ("normal",), "show normals"),
    Binding("_5", "set_view", ("eccentricity",), "eccentricity overlay (fovea, 10 deg rings)"),
    Binding("B", "cycle_view", (), "next buffer view"),
    Binding("G", "cycle_gaze_mode", (), "gaze: mouse / fixed (centre) / fixate / trace"),
    Binding("F", "request_pick", (), "fixate the world point under the mouse", shift=False),
    Binding("F", "next_gaze_target", (), "fixate the scene's next gaze target", shift=True),
    Binding("Z", "step_smoothing", (-1,), "gaze smoothing down"),
    Binding("X", "step_smoothing", (1,), "gaze smoothing up"),
    Binding("C", "step_latency", (-1,), "gaze latency down"),
    Binding("V", "step_latency", (1,), "gaze latency up"),
    Binding("R", "reset_camera", (), "reset the head to the scene's camera"),
    Binding("S", "request_screenshot", (), "screenshot: PNG + JSON sidecar", ctrl=True),
    Binding("P", "request_screenshot", (), "screenshot: PNG + JSON sidecar"),
    Binding("H", "toggle_help", (), "this help"),
    Binding("I", "toggle_hud", (), "HUD on/off"),
    Binding("ESCAPE", "request_quit", (), "quit"),
)

KEY_LABELS = {
    "BRACKETLEFT": "[", "BRACKETRIGHT": "]", "SEMICOLON": ";", "APOSTROPHE": "'", "COMMA": ",",
    "PERIOD": ".", "MINUS": "-", "EQUAL": "=", "SPACE": "Space", "TAB": "Tab", "ESCAPE": "Esc",
}


def _label(b: Binding) -> str:
    name = KEY_LABELS.get(b.key, b.key.lstrip("_"))
    return ("Ctrl+" if b.ctrl else "") + ("Shift+" if b.shift else "") + name


def keys_help() -> str:
    """The key table as text (help overlay and `fovray view --help`)."""
    lines = ["W A S D / Q E   fly forward, left, back, right / down, up (Shift: faster)",
             "mouse drag      turn the head (yaw / pitch)",
             "mouse           gaze (in gaze mode 'mouse'); x within each eye's half"]
    merged: dict[tuple, list[str]] = {}
    for b in BINDINGS:
        merged.setdefault((b.method, b.args, b.help), []).append(_label(b))
    for (_, _, text), labels in merged.items():
        lines.append(f"{' / '.join(labels):<15} {text}")
    lines.append("HUD dots        white: gaze measured now; red: gaze rendered (after latency, smoothing)")
    return "\n".join(lines)



def fit_rect(win_w: int, win_h: int, img_w: int, img_h: int) -> tuple[int, int, int, int]:
    """(x, y, w, h) of the largest image rectangle with the image's aspect, centred in the window
    (window coordinates, y up). An integer scale when the window allows it, so pixels stay sharp."""
    s = min(win_w / img_w, win_h / img_h)
    if s >= 1.0:
        s = math.floor(s)
    w, h = max(1, round(img_w * s)), max(1, round(img_h * s))
    return (win_w - w) // 2, (win_h - h) // 2, w, h


class ViewerState(GazeModes):
    """Everything the viewer can change, and the key table's methods. No window, no renderer.

    `width`/`height` are the per-eye display size; `head` the starting head pose (R returns to it);
    `scale` the scene's size in metres-ish (sets the fly speed: a fifth of it per second);
    `foveation` the Foveation to start from (the keys change it with `dataclasses.replace`, and the
    core applies it whenever it is no longer the one the renderer has).
    """

    def __init__(self, width: int, height: int, head: HeadPose, *, scale: float = 5.0,
                 foveation=None, ipd: float = 0.063,
                 gaze_mode: str = "mouse", gaze=None, fixate=None, gaze_targets=(), trace: GazeTrace | None = None,
                 smoothing_ms: float = 0.0, latency_ms: float = 0.0, view: str = "final", layout: str = "stereo",
                 profile_every: int = 30, vfov_deg: float = 45.0):
        self.width, self.height = int(width), int(height)
        self.home = copy_head(head)
        self.head = copy_head(head)
        self.speed = 0.2 * float(scale)  # per second
        self.vfov_deg = float(vfov_deg)
        from ..render import Foveation  # here, not at the top: the state is testable without a renderer

        if foveation is None:
            foveation = Foveation()
        if not isinstance(foveation, Foveation):
            raise FovrayError(f"foveation {foveation!r:.60} is not usable: allowed a Foveation")
        self.foveation = foveation  # frozen: a knob replaces it, so the core sees a new one
        self.fitted_alpha: float | None = None  # the renderer's alpha for 'mar' (set by the core)
        self.ipd = float(ipd)
        self.init_gaze(gaze_mode, gaze, fixate, gaze_targets, trace, smoothing_ms, latency_ms)
        # display
        self.view, self.layout = view, layout
        if view not in VIEWS:
            raise FovrayError(f"view {view!r} is unknown: allowed {', '.join(VIEWS)}")
        if layout not in LAYOUTS:
            raise FovrayError(f"eye layout {layout!r} is unknown: allowed {', '.join(LAYOUTS)}")
        self.show_help, self.show_hud = False, True
        self.profile_every = int(profile_every)
        # input
        self.held: set[str] = set()
        self.fast = False
        self.window_size = (2 * self.width, self.height)
        self.mouse_px: tuple[int, float, float] | None = None  # (eye, x, y) display pixels under the mouse
        self.t: float | None = None
        # requests the core acts on after the next frame
        self.pick_pending = self.screenshot_pending = self.quit = False
        self.message, self.message_t = "", 0.0

    # -- keys ----------------------------------------------------------------------------------

    def press(self, key: str, shift: bool = False, ctrl: bool = False) -> str | None:
        """A key went down. Returns the method it ran (None: not bound)."""
        if key in ("LSHIFT", "RSHIFT"):
            self.fast = True
            return None
        if key in MOVE_KEYS and not ctrl:
            self.held.add(key)
            return "move"
        for b in BINDINGS:
            if b.key == key and b.ctrl == ctrl and (b.shift is None or b.shift == shift):
                getattr(self, b.method)(*b.args)
                return b.method
        return None

    def release(self, key: str) -> None:
        if key in ("LSHIFT", "RSHIFT"):
            self.fast = False
        self.held.discard(key)

    def say(self, text: str) -> None:
        self.message, self.message_t = text, (self.t or 0.0)

    # -- foveation knobs -----------------------------------------------------------------------

    def _change(self, **fields) -> None:
        self.foveation = replace(self.foveation, **fields)

    def step_ratio(self, direction: int) -> None:
        r = self.foveation.ratio * (RATIO_STEP if direction > 0 else 1.0 / RATIO_STEP)
        # an explicit --buffer gives way to the ratio knob
        self._change(ratio=round(min(RATIO_MAX, max(RATIO_MIN, r)), 6), buffer=None)

    def step_alpha(self, direction: int) -> None:
        a = self.foveation.alpha
        a = a if a != "mar" else (self.fitted_alpha or 1.0)
        a = round(float(a) / ALPHA_STEP) * ALPHA_STEP + direction * ALPHA_STEP
        self._change(alpha=min(ALPHA_MAX, max(ALPHA_MIN, a)))

    def set_alpha_mar(self) -> None:
        self._change(alpha="mar")

    def step_blur(self, direction: int) -> None:
        self._change(blur=min(BLUR_MAX, max(BLUR_MIN, round(self.foveation.blur + direction * BLUR_STEP, 6))))

    def cycle_lens(self) -> None:
        lens = self.foveation.lens
        i = LENSES.index(lens) if lens in LENSES else -1
        self._change(lens=LENSES[(i + 1) % len(LENSES)])

    def toggle_foveation(self) -> None:
        self._change(enabled=not self.foveation.enabled)

    def toggle_inset(self) -> None:
        self._change(inset=not self.foveation.inset)

    def step_ipd(self, direction: int) -> None:
        self.ipd = min(IPD_MAX, max(IPD_MIN, round(self.ipd + direction * IPD_STEP, 6)))

    # -- display -------------------------------------------------------------------------------

    def set_view(self, view: str) -> None:
        if view not in VIEWS:
            raise FovrayError(f"view {view!r} is unknown: allowed {', '.join(VIEWS)}")
        self.view = view

    def cycle_view(self) -> None:
        self.view = VIEWS[(VIEWS.index(self.view) + 1) % len(VIEWS)]

    def cycle_layout(self) -> None:
        self.layout = LAYOUTS[(LAYOUTS.index(self.layout) + 1) % len(LAYOUTS)]
        self._remap_mouse()

    def toggle_help(self) -> None:
        self.show_help = not self.show_help

    def toggle_hud(self) -> None:
        self.show_hud = not self.show_hud

    def request_screenshot(self) -> None:
        self.screenshot_pending = True

    def request_quit(self) -> None:
        self.quit = True

    # -- mouse and camera ----------------------------------------------------------------------

    def image_size(self) -> tuple[int, int]:
        return (2 * self.width if self.layout == "stereo" else self.width), self.height

    def image_rect(self) -> tuple[int, int, int, int]:
        return fit_rect(*self.window_size, *self.image_size())

    def resize(self, win_w: int, win_h: int) -> None:
        self.window_size = (int(win_w), int(win_h))

    def window_to_display(self, mx: float, my: float):
        """Window point (y up) -> (eye, x, y) in that eye's display pixels (y down), or None if
        the point is off the image."""
        x0, y0, w, h = self.image_rect()
        iw, ih = self.image_size()
        u, v = (mx - x0) * iw / w, (y0 + h - my) * ih / h
        if not (0 <= u < iw and 0 <= v < ih):
            return None
        if self.layout == "stereo":
            eye = int(u // self.width)
            return eye, u - eye * self.width, v
        return (0 if self.layout == "left" else 1), u, v

    def mouse(self, mx: float, my: float) -> None:
        """Mouse moved to window point (mx, my): the gaze follows (both eyes, same normalised point)."""
        self._mouse_xy = (mx, my)
        self._remap_mouse()

    def _remap_mouse(self) -> None:
        xy = getattr(self, "_mouse_xy", None)
        if xy is None:
            return
        x0, y0, w, h = self.image_rect()
        iw, _ = self.image_size()
        self.mouse_px = self.window_to_display(*xy)
        # off the image the gaze clamps to its edge, so it never jumps
        u = min(max((xy[0] - x0) * iw / w, 0.0), iw - 1e-6)
        gx = (u % self.width) / self.width
        gy = min(max((y0 + h - xy[1]) / h, 0.0), 1.0)
        self.mouse_gaze = np.array([[gx, gy], [gx, gy]])

    def drag(self, dx: float, dy: float) -> None:
        """Mouse dragged by (dx, dy) window pixels (y up): look that way."""
        self.head = turn(self.head, -dx * TURN_DEG_PER_PX, dy * TURN_DEG_PER_PX)

    def reset_camera(self) -> None:
        self.head = copy_head(self.home)
        self.filter.reset()
        self.say("camera reset")

    def update(self, now: float) -> None:
        """Advance the clock to `now` (seconds): fly for the time the movement keys were held."""
        dt = 0.0 if self.t is None else max(0.0, now - self.t)
        self.t = now
        if self.held and dt > 0:
            v = np.zeros(3)
            for k in self.held:
                v += MOVE_KEYS.get(k, (0, 0, 0))
            n = float(np.linalg.norm(v))
            if n > 0:
                v *= self.speed * (FAST if self.fast else 1.0) * dt / n
                self.head = fly(self.head, *v)

    def knobs_text(self, buffer: tuple[int, int] | None = None) -> str:
        """The knobs, for the HUD; `buffer` (the renderer's log-polar size per eye) where known."""
        f = self.foveation
        if f.enabled:
            alpha = f"{f.alpha:g}" if f.alpha != "mar" else (
                f"mar={self.fitted_alpha:.2f}" if self.fitted_alpha else "mar")
            buf = f" buf {buffer[0]}x{buffer[1]}" if buffer is not None else ""
            lens = f.lens if isinstance(f.lens, str) else "custom"
            inset = "on" if f.inset else "off"
            fov = f"foveated ratio {f.ratio:.3g}{buf} alpha {alpha} blur {f.blur:g} lens {lens} inset {inset}"
        else:
            fov = "FULL resolution (foveation off)"
        return (f"{fov} | ipd {self.ipd * 1e3:.0f} mm\n"
                f"gaze {self.gaze_mode} (L {self.gaze[0, 0]:.2f},{self.gaze[0, 1]:.2f} R {self.gaze[1, 0]:.2f},"
                f"{self.gaze[1, 1]:.2f}) smoothing {self.filter.smoothing_ms:g} ms latency "
                f"{self.filter.latency_ms:g} ms | view {self.view} {self.layout}")
