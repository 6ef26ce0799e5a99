"""Tracking stage: observations -> 3-D estimates (paper Sec. 4-5, DESIGN.md "Tracker").

Modules, one implementation each: ``iqr`` (Tukey fences, circular for azimuth),
``doa_window`` (per-array DoA history and window statistics), ``motion`` (Table 1 with
hysteresis), ``nlos`` (residual about the local DoA trend + quality + level), ``dynamics``
(eqs. 1, 3, 4 corrected; online hover calibration), ``height`` (eqs. 5, 6 with variance),
``triangulation`` (the paper's baseline), ``aim_filter`` (default EKF), ``paper_filter``
(Algorithm 1), ``tracker`` (the pipeline).
"""

from aim_mav.tracking.errors import TrackingError
from aim_mav.tracking.height import HeightEstimate, height_horizontal, height_vertical
from aim_mav.tracking.iqr import iqr_inliers, iqr_mean, iqr_smooth_series
from aim_mav.tracking.motion import MotionClassifier, MotionConfig, classify_table1
from aim_mav.tracking.nlos import NlosConfig, NlosDetector
from aim_mav.tracking.tracker import Aids, Tracker, TrackerConfig, TrackerSummary, aids_from_manifest, track_windows
from aim_mav.tracking.aim_filter import AimFilter
from aim_mav.tracking.dynamics import ThrustCalibration
from aim_mav.tracking.geometry import ArrayPose, poses_from_placements
from aim_mav.tracking.paper_filter import PaperFilter
from aim_mav.tracking.triangulation import Triangulation, triangulate, triangulate_observations, triangulate_window

__all__ = [
    "Aids",
    "AimFilter",
    "ArrayPose",
    "PaperFilter",
    "ThrustCalibration",
    "poses_from_placements",
    "triangulate_window",
    "aids_from_manifest",
    "track_windows",
    "HeightEstimate",
    "MotionClassifier",
    "MotionConfig",
    "NlosConfig",
    "NlosDetector",
    "Tracker",
    "TrackerConfig",
    "TrackerSummary",
    "TrackingError",
    "Triangulation",
    "classify_table1",
    "height_horizontal",
    "height_vertical",
    "iqr_inliers",
    "iqr_mean",
    "iqr_smooth_series",
    "triangulate",
    "triangulate_observations",
]
