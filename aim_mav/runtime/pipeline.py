"""The offline pipeline: recording -> front end -> tracker -> estimates.

The same stages run live (:mod:`aim_mav.runtime.cmd_run`); only the source and the clock
differ. This module is where the stages meet, so it is the one place that imports them all.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal

import numpy as np

from aim_mav.audio import Recording, open_recording
from aim_mav.config import DroneProfile, load_drone
from aim_mav.errors import AimError
from aim_mav.records import Estimate, Observation

__all__ = ["TrackResult", "resolve_drone", "track_recording", "iter_track", "truth_errors_m"]

Mode = Literal["aim", "paper"]
IDENTIFY_S = 10.0   # audio the identifier hears when the manifest names no drone


@dataclass(eq=False)
class TrackResult:
    """Everything one run of the tracker over a recording produced."""

    estimates: list[Estimate]
    observations: list[tuple[float, list[Observation]]] = field(repr=False)
    summary_text: str
    drone: DroneProfile
    drone_source: str           # "manifest" or "identified (confidence 0.97)"
    duration_s: float


def resolve_drone(recording: Recording, *, override: str | None = None) -> tuple[DroneProfile, str]:
    """The drone profile: ``override``, the manifest's, or identified from the sound.

    Identification (paper Sec. 4.2) runs on the first ``IDENTIFY_S`` of the first array's first microphone; an
    "unknown" answer is an error that says how to name the drone instead.
    """
    m = recording.manifest
    if override:
        return load_drone(override, relative_to=Path.cwd(), source="--drone", key="drone"), "command line"
    if m.drone is not None:
        return m.drone, "manifest"
    from aim_mav.identify import Identifier

    ident = Identifier.load()
    x = recording.read_array(m.arrays[0].id)[0, : int(IDENTIFY_S * m.sample_rate_hz)]
    result = ident.identify(x, m.sample_rate_hz)
    if result.name == "unknown":
        raise AimError(
            f"{m.path}: the manifest names no drone and its sound matches no known profile "
            f"(best guess confidence {result.confidence:.2f}); add 'drone: NAME' to the manifest"
        )
    return load_drone(result.name), f"identified (confidence {result.confidence:.2f})"


def iter_track(
    recording: Recording,
    drone: DroneProfile,
    *,
    mode: Mode = "aim",
    use_aids: bool = True,
    config=None,                      # aim_mav.tracking.TrackerConfig; None: the defaults
    sink: list[tuple[float, list[Observation]]] | None = None,
    tracker_out: list | None = None,
) -> Iterator[Estimate]:
    """Estimates as the windows of the recording are processed, one per update.

    ``sink`` collects every window's observations; ``tracker_out`` receives the tracker
    (for its summary and per-array LoS state while iterating).
    """
    from aim_mav.frontend import observe
    from aim_mav.tracking import Aids, Tracker, TrackerConfig, aids_from_manifest

    m = recording.manifest
    tracker = Tracker(
        [a.placement for a in m.arrays],
        drone,
        speed_of_sound_m_s=m.speed_of_sound_m_s,
        mode=mode,
        aids=aids_from_manifest(m) if use_aids else Aids(),
        config=config or TrackerConfig(),
    )
    if tracker_out is not None:
        tracker_out.append(tracker)
    for t_s, obs in observe(recording, drone=drone):
        if sink is not None:
            sink.append((t_s, obs))
        est = tracker.update(t_s, obs)
        if est is not None:
            yield est


def track_recording(
    manifest_path: str | os.PathLike[str] | Recording,
    *,
    mode: Mode = "aim",
    drone: str | None = None,
    use_aids: bool = True,
    progress: Callable[[float], None] | None = None,
) -> TrackResult:
    """Track a whole recording; ``progress`` gets the fraction of audio done."""
    rec = manifest_path if isinstance(manifest_path, Recording) else open_recording(manifest_path)
    profile, source = resolve_drone(rec, override=drone)
    observations: list[tuple[float, list[Observation]]] = []
    trackers: list = []
    estimates: list[Estimate] = []
    for est in iter_track(rec, profile, mode=mode, use_aids=use_aids, sink=observations, tracker_out=trackers):
        estimates.append(est)
        if progress is not None and observations:
            progress(min(1.0, observations[-1][0] / max(rec.duration_s, 1e-9)))
    summary = trackers[0].summary().report() if trackers else ""
    return TrackResult(estimates, observations, summary, profile, source, rec.duration_s)


def truth_errors_m(result: TrackResult, truth) -> np.ndarray:
    """3-D error of every estimate against truth at its (emission) time."""
    from aim_mav.eval.metrics import estimate_errors_m

    return estimate_errors_m(result.estimates, truth)
