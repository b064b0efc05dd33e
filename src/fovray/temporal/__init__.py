"""Temporal quality: clips along a head path with a gaze over time against a supersampled
ground-truth clip (temporal error and static error by eccentricity band, fovea PSNR, FovVideoVDP)."""

from .clip_metrics import BAND_EDGES, BAND_NAMES, ClipErrors, eccentricity_map, frame_eccentricity, video_jod
from .motion_sweep import MotionSetting, format_table, motion_settings, run_motion_sweep
from ..motion.clip import render_clip
from .options import add_motion_arguments, gaze_source, motion_sweep_from_args, parse_jod_eyes
from .report import OUTPUT_NAMES, check_motion_out, write_motion_sweep

__all__ = ["BAND_EDGES", "BAND_NAMES", "OUTPUT_NAMES", "ClipErrors", "MotionSetting", "add_motion_arguments",
           "check_motion_out", "eccentricity_map", "format_table", "frame_eccentricity", "gaze_source",
           "motion_settings", "motion_sweep_from_args", "parse_jod_eyes", "render_clip",
           "run_motion_sweep", "video_jod", "write_motion_sweep"]
