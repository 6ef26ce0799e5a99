"""MAVLink bridge: estimates -> external navigation (PX4/ArduPilot), QGroundControl markers, tlog.

This stage sees :class:`aim_mav.records.Estimate` only (never audio, front end or simulator).
pymavlink is loaded lazily, by the first function that needs it (:mod:`aim_mav.mavlink._dialect`),
so importing this package does no work. Names are resolved on first access.
"""

from __future__ import annotations

import importlib
from typing import Any

__all__ = [
    "Bridge", "OutputSpec", "PublishResult", "BridgeStatus", "OutputStatus", "load_signing_key",
    "MockAutopilot", "MockReport",
    "ExtNavChecker", "Verdict",
    "LinkClock", "MonotonicClock", "SimulatedClock",
    "TlogWriter", "TlogRecord", "read_tlog",
    "enu_to_ned", "ned_to_enu", "cov_enu_to_ned", "enu_to_geodetic", "geodetic_to_enu",
    "encode_estimate", "vision_position_estimate", "vision_speed_estimate", "odometry", "gps_input",
    "adsb_vehicle", "icao_address", "pose_covariance_21",
    "audit", "AuditFinding", "read_param_file", "fetch_params",
    "stream_estimates", "StreamSummary", "stream_to_mock", "MockStreamResult",
]

_WHERE = {
    "Bridge": "bridge", "OutputSpec": "bridge", "PublishResult": "bridge", "BridgeStatus": "bridge",
    "OutputStatus": "bridge", "load_signing_key": "bridge",
    "MockAutopilot": "mock", "MockReport": "mock",
    "ExtNavChecker": "acceptance", "Verdict": "acceptance",
    "LinkClock": "clock", "MonotonicClock": "clock", "SimulatedClock": "clock",
    "TlogWriter": "tlog", "TlogRecord": "tlog", "read_tlog": "tlog",
    "enu_to_ned": "frames", "ned_to_enu": "frames", "cov_enu_to_ned": "frames", "enu_to_geodetic": "frames",
    "geodetic_to_enu": "frames",
    "encode_estimate": "messages", "vision_position_estimate": "messages", "vision_speed_estimate": "messages",
    "odometry": "messages", "gps_input": "messages", "adsb_vehicle": "messages", "icao_address": "messages",
    "pose_covariance_21": "messages",
    "audit": "params", "AuditFinding": "params", "read_param_file": "params", "fetch_params": "fetch",
    "stream_estimates": "stream", "StreamSummary": "stream", "stream_to_mock": "session",
    "MockStreamResult": "session",
}


def __getattr__(name: str) -> Any:
    mod = _WHERE.get(name)
    if mod is None:
        raise AttributeError(f"module 'aim_mav.mavlink' has no attribute {name!r}")
    return getattr(importlib.import_module(f"aim_mav.mavlink.{mod}"), name)


def __dir__() -> list[str]:
    return sorted(__all__)
