"""The display: what an eye sees and how a frame reaches it. The camera (head pose, eyes), the
pinhole maps between pixels and rays, the headset model with its hidden area, the headset files,
and the display transform (exposure, tone mapper, sRGB).

Importing this package imports none of its modules: pinhole and camera pull in Warp, and loading
a headset file needs none."""
