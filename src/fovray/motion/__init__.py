"""Motion as input: head paths (paths.py) and gaze over time (gaze.py) for clips (`fovray video`), and the clip loop (clip.py)."""

from .clip import render_clip
from .gaze import FixedGaze, Fixation, GazeTrace, angular_speed_deg_s, read_trace, saccade_trace
from .paths import BUILTIN_PATHS, HeadPath, Key, builtin_path, load_path, read_path

__all__ = ["BUILTIN_PATHS", "FixedGaze", "Fixation", "GazeTrace", "HeadPath", "Key", "angular_speed_deg_s",
           "builtin_path", "load_path", "read_path", "read_trace", "render_clip", "saccade_trace"]
