"""fovray: foveated stereo ray tracing for VR on NVIDIA Warp."""

from ._version import __version__
from .errors import FovrayError

# The API, imported on first use: importing fovray (e.g. for the CLI's --help) must not initialise
# Warp. Each name comes from the module that defines it; the imports stay literal so that the
# import-layer test (tests/package/test_layers.py) sees these edges.
__all__ = ["FovrayError", "Renderer", "Foveation", "Frame", "select_device", "load_scene", "Scene",
           "HeadPose", "load_headset", "Headset", "__version__"]


def __getattr__(name):
    if name in ("Renderer", "Foveation", "Frame", "select_device"):
        from . import render

        return getattr(render, name)
    if name in ("load_scene", "Scene"):
        from . import scene

        return getattr(scene, name)
    if name == "HeadPose":
        from .display import camera

        return camera.HeadPose
    if name == "Headset":
        from .display import headset

        return headset.Headset
    if name == "load_headset":
        from .display import headset_file

        return headset_file.load_headset
    raise AttributeError(f"module 'fovray' has no attribute {name!r}")


def __dir__():
    return sorted({*globals(), *__all__})
