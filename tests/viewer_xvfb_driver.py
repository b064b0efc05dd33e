"""Drives the real pyglet viewer window on a display (Xvfb in tests/viewer/test_viewer_window.py), in its own
process so that pyglet's display connection never outlives the X server.

    python tests/viewer_xvfb_driver.py OUT_DIR                      (DISPLAY set; CPU, 64x48 per eye)
    python tests/viewer_xvfb_driver.py OUT_DIR --egl --device cuda  (a GPU machine, no display:
        pyglet's headless EGL context on the NVIDIA GPU, so the CUDA-GL interop path runs)
    options: --size WxH (timing size, default 64x48), --no-interop

Exit 0: OUT_DIR/result.json (also printed) holds the checks and timings. Exit 3: no window could be
opened (the reason on stderr, one line): the test skips.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

W, H, SCALE = 64, 48, 4


def main(out_dir: Path, device: str = "cpu", egl: bool = False, size=(W, H), interop: bool = True) -> int:
    if egl:
        import pyglet

        pyglet.options["headless"] = True
    from fovray.render import Renderer
    from fovray.scene import load_scene
    from fovray.viewer import ViewerState
    from fovray.viewer.core import ViewerCore

    try:
        from fovray.viewer import window as vw
        from pyglet.window import key
    except Exception as exc:  # noqa: BLE001 - any failure to reach GL means: skip
        print(f"pyglet cannot open a window: {type(exc).__name__}: {exc}".splitlines()[0], file=sys.stderr)
        return 3

    scene = load_scene(None)
    r = Renderer(scene, width=W, height=H, device=device, notice=None)
    st = ViewerState(W, H, r.head, gaze_targets=[(t.name, t.position) for t in scene.gaze_targets])
    core = ViewerCore(r, st, shots_dir=out_dir)
    try:
        win = vw.ViewerWindow(core, scale=SCALE, hud=False, interop=interop)
    except Exception as exc:  # noqa: BLE001
        print(f"pyglet cannot open a window: {type(exc).__name__}: {exc}".splitlines()[0], file=sys.stderr)
        return 3

    result = {"window": list(win.get_size()), "upload": win.upload.name, "checks": []}
    clock = [0.0]

    def frame():
        win.dispatch_events()  # delivers the queued key/mouse events, as the event loop would
        clock[0] += 1 / 60
        win.render_frame(clock[0])
        img = win.read_back()
        win.flip()
        return img

    def reference():
        ref = Renderer(scene, width=W, height=H, device=device, notice=None, foveation=st.foveation, ipd=st.ipd)
        g = st.gaze
        return ref.render(head=st.head, gaze=(tuple(g[0]), tuple(g[1]))).image

    def check(name, shown, ref):
        x0, y0, w, h = st.image_rect()
        wh = win.get_size()[1]
        iw, ih = st.image_size()
        s = w // iw
        # window rows are top-first here; the image rectangle's top is at wh - (y0 + h)
        top = wh - (y0 + h)
        px = shown[top + s // 2: top + h: s, x0 + s // 2: x0 + w: s]
        diff = np.abs(px.astype(int) - ref.astype(int))
        result["checks"].append({"name": name, "shape": list(px.shape), "ref_shape": list(ref.shape),
                                 "max_abs": int(diff.max()) if px.shape == ref.shape else None,
                                 "gaze": st.gaze.tolist(), "ratio": st.foveation.ratio, "enabled": st.foveation.enabled})

    for _ in range(3):
        frame()
    check("start", frame(), reference())

    win.dispatch_event("on_key_press", key.BRACKETLEFT, 0)  # ratio down
    win.dispatch_event("on_mouse_motion", int(0.3 * win.width / 2), int(0.7 * win.height), 0, 0)  # gaze
    frame()
    check("ratio down + gaze moved", frame(), reference())

    win.dispatch_event("on_key_press", key.SPACE, 0)  # foveation off: the full-resolution reference
    frame()
    check("foveation off", frame(), reference())

    win.dispatch_event("on_key_press", key.SPACE, 0)  # and on again
    win.dispatch_event("on_key_press", key.TAB, 0)  # left eye only
    frame()
    check("left eye", frame(), reference()[:, :W])
    win.dispatch_event("on_key_press", key.TAB, 0)
    win.dispatch_event("on_key_press", key.TAB, 0)  # back to stereo

    win.dispatch_event("on_key_press", key.P, 0)  # screenshot
    frame()
    result["shots"] = [str(p) for p in core.shots]

    result["device"] = r.device
    win.close()
    result["timing"] = time_frames(scene, device, size, interop, vw)
    print(json.dumps(result))
    (out_dir / "result.json").write_text(json.dumps(result, indent=1))
    return 0


def time_frames(scene, device, size, interop, vw, n=30) -> dict:
    """Per-frame cost of the whole viewer frame (step + upload + draw + flip, then glFinish so the
    GPU's part counts too), compiled and warm, HUD on as a user has it."""
    from pyglet import gl

    from fovray.render import Renderer
    from fovray.viewer import ViewerState
    from fovray.viewer.core import ViewerCore

    w, h = size
    r = Renderer(scene, width=w, height=h, device=device, notice=None)
    st = ViewerState(w, h, r.head)
    win = vw.ViewerWindow(ViewerCore(r, st), interop=interop)
    clock = 0.0
    for i in range(n + 5):
        if i == 5:
            for k in win.ms:
                win.ms[k].clear()
            t0 = time.perf_counter()
        win.dispatch_events()
        clock += 1 / 60
        st.mouse(win.width * (0.3 + 0.01 * (i % 20)), win.height * 0.5)  # the gaze moves every frame
        win.render_frame(clock)
        win.flip()
        gl.glFinish()
    out = {"size": f"2x{w}x{h}", "window": list(win.get_size()), "upload": win.upload.name,
           "frame_ms": (time.perf_counter() - t0) * 1e3 / n, "phases_ms": win.timing_summary()}
    win.close()
    return out


if __name__ == "__main__":
    import argparse

    ap = argparse.ArgumentParser()
    ap.add_argument("out_dir")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--egl", action="store_true")
    ap.add_argument("--size", default=f"{W}x{H}")
    ap.add_argument("--no-interop", action="store_true")
    a = ap.parse_args()
    sys.exit(main(Path(a.out_dir), a.device, a.egl, tuple(int(v) for v in a.size.split("x")), not a.no_interop))
