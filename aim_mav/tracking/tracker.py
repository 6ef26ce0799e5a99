"""The tracker: observations (per array, per 50 ms window) -> one 3-D estimate per update.

Pipeline of one :meth:`Tracker.update` (DESIGN.md "Tracker", paper Sec. 4-5):

1. per array: DoA history, IQR cleaning (circular azimuth), window statistics
   (:mod:`~aim_mav.tracking.doa_window`), NLoS state (:mod:`~aim_mav.tracking.nlos`);
2. the BPF of the best array -> S = sum F^2, peak count, thrust ratio S / S_h, online hover
   calibration of S_h (:mod:`~aim_mav.tracking.dynamics`); eq. 3 integrated to an acoustic
   horizontal speed whenever the rotors split (only once calibrated);
3. motion class, Table 1 with hysteresis (:mod:`~aim_mav.tracking.motion`); in the default
   mode also the thrust hint, "yaw" with acoustic speed read as horizontal, a moving
   track read as horizontal when no DoA shows motion, and (for the reported label only) an
   in-place yaw read from its rotor split;
4. the first fix (see below), then the filter: ``mode="aim"`` (default,
   :class:`~aim_mav.tracking.aim_filter.AimFilter`) or ``mode="paper"`` (Algorithm 1,
   :class:`~aim_mav.tracking.paper_filter.PaperFilter`);
5. an :class:`~aim_mav.records.Estimate` (its covariance with the slow errors the filter
   does not estimate, the DoA biases: :meth:`Tracker._reported_cov`) stamped at *emission* time
   ``t_e = t_h - r / c`` with r the range from the estimate to the nearest array heard in
   this update (other arrays' bearings are applied at their own emission times through the
   velocity term of the bearing Jacobian).

Default mode, per update: predict (white acceleration per motion class, acoustic a_z as
input in hover/vertical); bearings of every LoS array (gated; a LoS array that keeps being
gated out inflates P); the level of each array by spherical spreading with a source-level
state per array and path type (a range cue); NLoS bearings, thinned and de-weighted, only
when no array is in LoS; ZUPT in hover/yaw (not while the sound says it accelerates),
v_z = 0 in horizontal and v_xy = 0 in vertical flight (not on a level leg of a route: a leg
flown along an array's line of sight moves its elevation alone, as a climb does); without
any LoS DoA the height is held, except in a climb or descent, which then flies on the
acoustic a_z alone (eq. 4, the paper's dynamics through NLoS), and off a route v_xy is pulled
weakly to 0 while some DoA is heard, or relaxes to 0 with a growing covariance when none is
(an honest coast); the acoustic speed |v_h| once the
direction of travel is known and LoS was recent; the aids; the open-side constraint (a
planar array cannot tell above from below its plane); a speed bound. With one array, each
horizontal leg also runs a mirrored hypothesis (radial velocity reversed) until the
bearings' elevation and the level decide between them (``reset_counter`` on a switch).

First fix, in order of preference: the take-off aid; a batch least-squares intersection of
the LoS bearings buffered since the last horizontal motion, each line shifted by the
vertical displacement integrated from the acoustic a_z since then (with several arrays this
is triangulation; with one array in a climb it is eq. 6 in vector form, profiled over
range); after ``acquire_timeout_s`` of sound without either, a prior (``prior_height_m``
above the array plane along the bearing, large covariance: the summary says so).

Real renders (simulator audio through the real front end) differ from the synthetic
observations in five ways the default mode now handles, each measured on tuning renders
(seed 0, /work/tune) against truth:

* the ceiling reflection biases the elevation UP near the array plane (+1.2..3.2 deg at
  measured 8-14 deg): subtracted per ``el_bias_table_deg`` in :meth:`Tracker._doa_unit`;
* forward flight shows ONE BPF family (the split is ~1.5 % at 1 m/s): a moving azimuth
  means horizontal, an elevation moving alone (against its own scatter) vertical
  (:mod:`~aim_mav.tracking.motion`, azimuth rule);
* a single array's range collapses toward the array in level flight (slow drone at short
  range explains a bearing drift most cheaply): the height is held outside vertical
  flight (``height_hold_sigma_m``) and the acoustic a_z drives the prediction only in
  vertical flight;
* behind an obstacle the DoA is a reflection's or a diffraction's (elevation +40 deg via
  the ceiling, or none at all): an elevation far off the filter's, or above
  ``max_height_m``, gives an azimuth-only update and, when persistent, makes the array NLoS
  (:meth:`Tracker.los_by_array`); a LoS-looking DoA whose source level sits below the
  array's LoS reference (a path over a rack's top or round its end) gives an azimuth-only
  update too where other arrays hold the range (``shadow_az_only``); with a route aid, the segment is chosen from the bearings
  and the progress along it (not from the short-biased estimate), the track is held between
  the segment's ends, and deaf stretches coast along the segment at the legs' cruise speed,
  braking into a waypoint where the route turns (:meth:`Tracker._route_dr_speed`);
* far from a floor array the elevation carries little range; the delay of the ceiling's
  echo behind the direct sound does (:meth:`Tracker._echo_update`, the height the same
  mirror state as below, learnt from the echoes while the position is sure);
* behind an obstacle a floor array often hears the drone only via the ceiling (same
  azimuth, elevation of the image at 2 z_c - z): the ceiling height is learned online
  (median of samples while the position is known, then a filter state) and such DoAs become
  full bearings on the image point (:meth:`Tracker._ceiling_update`, gated, no quality
  floor); a route is then followed through deaf stretches at the cruise speed of the legs
  flown with a direction measured, pausing at waypoints as long as at the heard ones;
* deeper behind an obstacle every DoA falls below the quality floor, but the median azimuth
  of a second of them still points at the drone (the path over the obstacle's top keeps the
  azimuth): when no other DoA is usable it gives a gated azimuth update, and on a route,
  when it keeps disagreeing with the dead-reckoned progress (a pause at a corner was not
  heard), the track snaps to where that azimuth meets the route (:meth:`Tracker._weak_update`).

Honest limits: with one planar array range is the weak direction. It comes from the
vertical dynamics, the level, the elevation (poor near the array plane) and the aids; a
level flight far from a single array without a take-off point or altitude aid is tracked
with a range error of tens of percent until the drone climbs, descends or comes closer.
"""

from __future__ import annotations

import bisect
import math
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from aim_mav.config import ArrayPlacement, DroneProfile
from aim_mav.records import Estimate, Motion, Observation, TrackStatus
from aim_mav.tracking.aim_filter import AimFilter, doa_bias_jacobian
from aim_mav.tracking.doa_window import DoaHistory, DoaWindowStats
from aim_mav.tracking.dynamics import (
    SpeedIntegrator, ThrustCalibration, YawIntegrator, family_split, sum_f2_hz2, vertical_accel_m_s2,
    yaw_accel_rad_s2,
)
from aim_mav.tracking.errors import TrackingError
from aim_mav.tracking.geometry import ArrayPose, tangent_basis, unit_from_az_el
from aim_mav.tracking.iqr import circular_mean_sum, wrap_pi
from aim_mav.tracking.motion import MotionClassifier, MotionConfig, classify_table1
from aim_mav.tracking.nlos import NlosConfig, NlosDetector

__all__ = ["Aids", "TrackerConfig", "TrackerSummary", "Tracker", "aids_from_manifest", "track_windows"]

AltitudeSource = Callable[[float], float] | tuple[Sequence[float], Sequence[float]]


@dataclass(frozen=True, eq=False)
class Aids:
    """Optional help from outside the acoustics.

    ``takeoff_m``: known take-off point (site frame). ``route_m`` [shape=(n, 3)]: a
    predefined route (polyline) the drone follows. ``altitude_source``: telemetry altitude
    (site z, m) as a callable ``t_s -> z_m`` (nan when unknown) or a series
    ``(t_s[], z_m[])`` interpolated linearly (nan outside it).
    """

    takeoff_m: tuple[float, float, float] | None = None
    route_m: np.ndarray | Sequence[Sequence[float]] | None = None
    altitude_source: AltitudeSource | None = None

    def __post_init__(self) -> None:
        if self.takeoff_m is not None:
            tk = np.asarray(self.takeoff_m, dtype=float)
            if tk.shape != (3,) or not np.isfinite(tk).all():
                raise TrackingError(f"Aids.takeoff_m: expected 3 finite numbers, got {self.takeoff_m!r}")
        if self.route_m is not None:
            r = np.asarray(self.route_m, dtype=float)
            if r.ndim != 2 or r.shape[1] != 3 or r.shape[0] < 2 or not np.isfinite(r).all():
                raise TrackingError(f"Aids.route_m: expected at least 2 finite [x, y, z] waypoints, got shape {r.shape}")
        src = self.altitude_source
        if src is not None and not callable(src):
            try:
                t, z = (np.asarray(v, dtype=float) for v in src)  # type: ignore[misc]
            except (TypeError, ValueError) as err:
                raise TrackingError("Aids.altitude_source: expected a callable t_s -> z_m or a (t_s[], z_m[]) series") from err
            if t.ndim != 1 or t.shape != z.shape or t.size < 2 or np.any(np.diff(t) <= 0):
                raise TrackingError(
                    f"Aids.altitude_source: series needs increasing t_s and equal lengths, got {t.shape} and {z.shape}"
                )

    def altitude_at(self, t_s: float) -> float:
        src = self.altitude_source
        if src is None:
            return float("nan")
        if callable(src):
            try:
                return float(src(t_s))
            except (TypeError, ValueError):
                return float("nan")
        t, z = (np.asarray(v, dtype=float) for v in src)
        if t_s < t[0] or t_s > t[-1]:
            return float("nan")
        return float(np.interp(t_s, t, z))


@dataclass(frozen=True)
class TrackerConfig:
    """Tuning of the tracker; defaults are for a ReSpeaker-class array at 20 Hz."""

    bearing_sigma_rad: float = 0.012       # in-plane DoA rms (sigma_xy) at quality 1
    min_doa_quality: float = 0.05
    gate_chi2: float = 16.0                # bearing innovation gate (2 dof)
    nlos_bearing_sigma_rad: float = 0.15   # NLoS bearings, used only when no array is in LoS
    nlos_update_every: int = 10            # ... once per this many windows (their errors are correlated)
    acquire_timeout_s: float = 3.0
    fix_sigma_m: float = 0.5               # batch fix accepted below this largest sigma
    prior_height_m: float = 1.5            # fallback: height above the array plane
    prior_range_m: float = 5.0             # fallback when the bearing is nearly in the array plane
    prior_sigma_m: float = 3.0
    lost_after_s: float = 10.0
    silence_lost_s: float = 2.0
    tracking_hold_s: float = 0.5           # "tracking" while a LoS bearing was used this recently
    zupt_sigma_m_s: float = 0.08
    zupt_max_accel_m_s2: float = 0.15      # no ZUPT while the acoustic a_z says the drone accelerates
    level_sigma_m_s: float = 0.15          # v_z = 0 in horizontal flight, v_xy = 0 in vertical flight
    # without a LoS DoA (behind a shelf) the height is held (v_z = 0), except in a climb or a
    # descent, flown on the acoustic a_z (eq. 4): see Tracker._nlos_climbing
    nlos_climb: bool = True
    nlos_vz_keep_m_s: float = 0.15
    nlos_climb_max_vh_m_s: float = 0.5
    q_still: float = 0.05                  # white-acceleration densities, m^2/s^3
    q_horizontal: float = 2.0
    q_vertical: float = 0.6
    q_coast_pos: float = 0.05              # extra position random walk (m^2/s) without LoS bearings
    tilt_noise_floor: float = 0.0005       # of S / S_h - 1, subtracted before eq. 3's arccos
    speed_los_memory_s: float = 5.0       # acoustic speed used up to this long after the last LoS bearing
    speed_max_site_arrays: int = 1         # ... applied only at a site with at most this many arrays (0: never)
    speed_sigma_m_s: float = 0.3          # acoustic |v_h| pseudo-measurement (eq. 3 integrated)
    altitude_sigma_m: float = 0.1
    route_sigma_m: float = 0.3
    route_el_deweight: float = 3.0         # route segment choice: elevation counts 1/3 of azimuth
    route_hold_windows: int = 3
    route_speed_sigma_m_s: float = 0.3     # deaf on a route: velocity along the segment at the legs' cruise speed
    route_brake_m_s2: float = 1.0          # ... braking into a waypoint where the route turns (Tracker._route_dr_speed)
    route_max_miss_rad: float = 0.15       # a bearing this far from both candidate segments does not vote
    route_vote_cap_rad: float = 0.05       # ... and a miss counts at most this much (a truncated square; 0: off)
    route_advance_m: float = 2.5           # the next segment only within this of the current one's end
    route_left_min_m: float = 1.0          # heard leaving a waypoint: this far along the next segment
    el_gate_deg: float = 8.0               # elevation this far off the filter's: not the direct path (0: off)
    el_off_inflate: int = 10               # this many elevation-off windows in a row inflate P
    coast_damp_sigma_m_s: float = 1.0      # without LoS DoA and route, a weak DoA heard: weak v_xy = 0
    coast_tau_s: float = 2.0               # no DoA at all, no route: v_xy relaxes to 0 with this time constant ...
    coast_speed_sigma_m_s: float = 1.0     # ... and its sigma to this
    los_doa_memory_s: float = 0.5          # no usable DoA this long: the array reads NLoS
    los_usable_share: float = 0.5          # ... nor below this running share of usable windows (report only)
    # shadow: a path that grazes an obstacle's edge keeps its direction (a DoA as good as
    # LoS) but loses >= 4.8 dB (Maekawa at zero detour); the source level (level + spreading
    # at the filter's range) falling this far below its LoS reference reads NLoS in the report (0: off)
    los_shadow_db: float = 3.0
    shadow_az_only: bool = True            # ... and while shadowed, with other arrays, its bearing is its azimuth only
    shadow_az_sigma_rad: float = 0.012     # ... at this sigma
    sporadic_az_only: bool = True          # ... and so does an array heard too rarely for DoA window stats
    los_shadow_rate: float = 0.1           # per-window rate of the source level's running mean
    los_shadow_ref_s: float = 5.0          # ... the LoS reference: a slower mean (10x slower in shadow)
    los_shadow_warmup: int = 40            # windows of level before the test reads anything ...
    # ... unless the reference came from the other arrays: an array first heard while others
    # hear the drone in LoS starts from their source level, and while shadowed so, before its
    # warm-up, its bearing is set aside (a path round a rack's end: 3.5-10 dB below the LoS
    # arrays' source level, which agree within +-2.3 dB, 5-95 %, warehouse tuning renders)
    los_shadow_peers: bool = True
    los_drop_db: float = 4.0               # one window this far below the LoS reference: not a LoS bearing (0: off) ...
    los_drop_s: float = 2.0                # ... within this long of the last LoS window at that level (a step),
    los_drop_other_s: float = 0.5          # ... while another array had one this recently
    max_height_m: float = 4.5              # above an array: higher elevations are reflections
    el_bad_report_rate: float = 0.25       # ... the same share for the reported LoS decision (los_by_array)
    el_bad_rate: float = 0.1               # running share of such windows; above 0.5 the array reads NLoS
    reflect_az_sigma_rad: float = 0.035    # azimuth-only update of such a window
    nlos_az_sigma_rad: float = 0.06        # azimuth-only update of an NLoS array
    # weak azimuths: deep behind an obstacle every window's DoA is below min_doa_quality, yet
    # their median over a second still points at the drone (the path over the obstacle's top
    # keeps the azimuth); used only when no other DoA is
    weak_az: bool = True
    weak_window_s: float = 1.0
    weak_min_n: int = 12                   # ... windows with a DoA in that second
    weak_max_iqr_deg: float = 30.0         # ... agreeing this well (interquartile range)
    weak_update_every: int = 5             # one update per this many windows (medians overlap)
    weak_relock_n: int = 3                 # on a route: this many rejections in a row, on the route, snap to it
    # ... unless that is on the next segment, further along the route than this: a track held
    # at a waypoint for the pause learnt at the others (longer than the drone's stop) or
    # dead-reckoned at a low leg speed lags by 1-3 m when the drone turns a corner
    weak_relock_ahead_m: float = 3.0
    az_gate_chi2: float = 9.0
    height_hold_sigma_m: float = 1.0       # level flight holds its height (0: off)
    height_hold_settle: int = 10           # quiet windows before the hold re-engages
    # reported covariance at a site of one array (default mode): what the filter does not
    # estimate (Tracker._reported_cov): an elevation bias of this sigma (deg, by the
    # estimate's elevation, interpolated, held beyond the ends; () = none), in range, and ...
    consider_el_bias_deg: tuple[tuple[float, float], ...] = (
        (7.0, 0.8), (11.5, 0.8), (15.0, 0.5), (20.0, 0.3))
    consider_height_m: float = 0.12        # ... a held height off by this sigma (no altitude aid), and ...
    consider_az_bias_deg: float = 0.25     # ... an azimuth bias of this sigma, across the range
    # ... and at a site of several arrays: each array's DoA biases (deg, by the estimate's
    # elevation from that array, interpolated, held beyond the ends; () = none), carried into
    # the position through the filter's own gains (AimFilter.track_biases)
    consider_doa_az_bias_deg: tuple[tuple[float, float], ...] = ((9.5, 0.7), (13.0, 0.25))
    consider_doa_el_bias_deg: tuple[tuple[float, float], ...] = ((6.0, 2.0), (13.0, 1.6), (17.5, 0.4))
    hold_release_accel_m_s2: float = 0.3   # |acoustic a_z| above this releases the hold
    hold_release_level_db: float = 0.8     # |running level innovation| above this releases it (0: off)
    hold_level_rate: float = 0.05          # ... its running-mean rate per window
    hold_chi2_el: float = 25.0             # an elevation-only DoA trend (climb signature) releases it
    level_climb: bool = True               # a level-released leg may climb (q_vertical, no v_z = 0)
    az_input_vertical_only: bool = True    # acoustic a_z as filter input only in vertical flight
    use_level: bool = True                 # spherical-spreading level as a range cue (a state per array)
    level_meas_sigma_db: float = 2.0       # level measurement rms in the filter
    level_nlos_sigma_db: float = 4.0       # NLoS: a diffracted path's level wanders more
    # random walk of each array's source levels (dB^2/s): slow drifts such as battery sag. The
    # geometry's ups and downs (directivity, reflections: +-1.5 dB on the renders) are no
    # drift, and a 10x faster walk let a range error built up in flight pass as a louder drone
    level_walk_db2_s: float = 0.001
    level_db_per_thrust_decade: float = 0.0  # loudness vs thrust (S = sum F^2); 0: not modelled
    level_sigma_db: float = 3.0            # per-window level scatter, for the radial-sign evidence
    max_speed_m_s: float = 6.0             # horizontal speed bound (indoor flight)
    yaw_max_speed_m_s: float = 0.4         # acoustic speed above which "yaw" is read as horizontal
    moving_track_speed_m_s: float = 0.5    # no DoA motion to read: a track faster than this is in horizontal flight (motion.py)
    hypothesis_max_s: float = 15.0         # ... or after this long, the better one so far
    hypothesis_chi2: float = 12.0          # NIS difference that decides the radial-sign hypothesis
    inflate_after_rejects: int = 5         # consecutive gated-out LoS bearings -> inflate P ...
    inflate_factor: float = 4.0
    inflate_max_sigma_m: float = 2.0       # ... not once a position sigma is this large (Tracker._widen)
    reinit_after_rejects: int = 40         # consecutive gated-out LoS windows -> re-acquire
    history_s: float = 3.2
    # measured elevation (deg) -> its median ceiling-reflection bias (deg), subtracted; () = off
    el_bias_table_deg: tuple[tuple[float, float], ...] = (
        (5.0, 0.0), (6.5, 0.7), (8.0, 1.2), (10.5, 1.7), (12.5, 2.9), (13.5, 3.2), (14.5, 0.9), (15.5, 1.2),
        (17.5, 0.5), (20.0, 0.6), (26.0, 0.3), (40.0, 0.3), (60.0, 0.0))
    # ceiling image (a horizontal mirror above the arrays, its height learned online): an
    # elevation far above the direct path's that matches the image of the filter's position
    # gives a full bearing on the image point, not just its azimuth
    ceiling_model: bool = True
    ceiling_cal_sigma_m: float = 0.3       # learn the mirror height only while the position is this sure
    ceiling_min_samples: int = 20          # ... from this many windows (median of the newest ...)
    ceiling_samples: int = 100             # ... this many)
    ceiling_max_mad_m: float = 0.3         # ... agreeing this well
    ceiling_sigma_scale: float = 1.5       # image bearing sigma_xy = this x the direct path's
    ceiling_init_sigma_m: float = 0.5      # the mirror-height state starts from the samples' median with this sigma
    # the ceiling's echo delay as a range cue (Tracker._echo_update), for arrays facing up
    ceiling_echo: bool = True
    ceiling_echo_sigma_m: float = 0.1      # one window's path difference (image minus direct)
    ceiling_echo_gate_chi2: float = 9.0    # innovation gate (1 dof: 3 sigma)
    ceiling_echo_az_deg: float = 20.0      # the ceiling's echo: from the drone's azimuth within this,
    ceiling_echo_rise: float = 0.08        # ... from higher up (|u_xy| shorter by this),
    ceiling_echo_rms_s: float = 3.1e-5     # ... its microphones' delays a plane wave to this (1.5 samples)
    ceiling_echo_max_mad_m: float = 0.1    # learn the height from echoes (as ceiling_min_samples) agreeing this well
    ceiling_echo_init_sigma_m: float = 0.05  # ... its sigma beyond what the position's gives
    use_iqr: bool = True                   # IQR cleaning of the DoA (paper Sec. 5.2); False: raw DoA
    use_kalman: bool = True                # paper mode: Kalman fusion (Alg. 1); False: per-window coordinates
    # paper mode: Table 1's DoA stability over this trailing window (the paper gives none).
    # Without the default mode's thrust hint, a 0.5 m/s climb seen from 5 m away moves the
    # elevation ~4 deg in 0.8 s, within a planar array's elevation scatter near the horizon:
    # Table 1 read most vertical windows as hover, which zeroes the eq. 4 integrator
    paper_motion_window_s: float = 1.6
    motion: MotionConfig = field(default_factory=MotionConfig)
    nlos: NlosConfig = field(default_factory=NlosConfig)


@dataclass(frozen=True)
class TrackerSummary:
    """What the tracker did and, in ``notes``, what it could not do."""

    mode: str
    n_updates: int
    n_estimates: int
    first_fix_t_s: float | None
    fix_source: str | None
    hover_calibrated: bool
    hover_windows: int
    los_fraction: dict[str, float]
    heard_fraction: float
    resets: int
    notes: tuple[str, ...]

    def report(self) -> str:
        lines = [
            f"tracker ({self.mode}): {self.n_updates} updates, {self.n_estimates} estimates, "
            f"first fix {'never' if self.first_fix_t_s is None else f'at {self.first_fix_t_s:.2f} s'}"
            + (f" ({self.fix_source})" if self.fix_source else ""),
            f"  heard the drone in {100 * self.heard_fraction:.0f} % of updates; hover calibration "
            + (f"from {self.hover_windows} windows" if self.hover_calibrated else "not done (profile value used)"),
            "  LoS: " + ", ".join(f"{k} {100 * v:.0f} %" for k, v in self.los_fraction.items()),
        ]
        lines += [f"  could not: {n}" for n in self.notes]
        return "\n".join(lines)


class _ArrayState:
    __slots__ = ("pose", "hist", "nlos", "n_seen", "n_los", "rejects", "el_bad", "el_off_run", "last_doa_t",
                 "n_accepted", "el_bad_fast", "weak", "weak_k", "weak_rej", "usable", "lev_n", "lev_fast", "lev_ref",
                 "lev_ok_t", "lev_dropped", "lev_peer")

    def __init__(self, pose: ArrayPose, cfg: TrackerConfig, mode: str, cap: int) -> None:
        self.pose = pose
        self.hist = DoaHistory(cap)
        self.nlos = NlosDetector(cfg.nlos, mode="paper" if mode == "paper" else "aim")
        self.n_seen = 0
        self.n_los = 0
        self.rejects = 0
        self.el_off_run = 0
        self.last_doa_t = -math.inf
        self.n_accepted = 0             # LoS bearings of this array the filter accepted
        self.el_bad_fast = 0.0          # the same share at the reporting rate (los_by_array)
        self.el_bad = 0.0      # running share of windows whose elevation is not the direct path's
        self.weak: deque[tuple[float, float]] = deque()  # (t, azimuth) of DoAs below the quality floor
        self.weak_k = 0        # windows since the last weak-azimuth update
        self.weak_rej = 0      # weak azimuths gated out in a row (on the route)
        self.usable = 1.0      # running share of windows with a DoA above the quality floor
        self.lev_n = 0         # windows of source level seen (los_shadow_db, los_drop_db)
        self.lev_fast = 0.0    # running mean of the source level (dB)
        self.lev_ref = 0.0     # a slower mean of that: the LoS reference (dB)
        self.lev_ok_t = -math.inf  # the last LoS window at the reference level (los_drop_db)
        self.lev_dropped = False   # the level fell by los_drop_db and has not come back halfway
        self.lev_peer = False      # the LoS reference started from the other arrays' (los_shadow_peers)

    def shadowed(self, cfg: TrackerConfig) -> bool:
        """The source level is ``los_shadow_db`` below its LoS reference (0: never)."""
        return (0 < cfg.los_shadow_db < self.lev_ref - self.lev_fast
                and (self.lev_n >= cfg.los_shadow_warmup or self.lev_peer))


class _RunningMedian:
    """Median of the newest ``maxlen`` values, kept sorted as they arrive (the value
    ``np.median`` of the same values gives, without sorting them on every window)."""

    def __init__(self, maxlen: int) -> None:
        self._fifo: deque[float] = deque(maxlen=maxlen)
        self._sorted: list[float] = []

    def add(self, x: float) -> float:
        """Append ``x`` (dropping the oldest when full) and return the median."""
        if len(self._fifo) == self._fifo.maxlen:
            old = self._fifo[0]
            del self._sorted[bisect.bisect_left(self._sorted, old)]
        self._fifo.append(x)
        bisect.insort(self._sorted, x)
        s, n = self._sorted, len(self._sorted)
        return s[n // 2] if n % 2 else (s[n // 2 - 1] + s[n // 2]) / 2.0


@dataclass
class _Line:
    t_s: float
    centre: np.ndarray
    u: np.ndarray
    e_az: np.ndarray
    e_el: np.ndarray
    s_az: float
    s_el: float
    z_rel: float
    rot: np.ndarray
    uxy: np.ndarray
    sxy: float


class Tracker:
    """AIM tracker over one or more arrays (see the module docstring).

    ``update(t_s, observations)`` takes the observations of one window (hearing time
    ``t_s`` on the recording clock, one per array, any subset of the arrays) and returns an
    :class:`~aim_mav.records.Estimate` -- or None before the first fix. After the first fix
    every update returns one (coasting with a growing sigma in NLoS or silence).
    """

    def __init__(
        self,
        arrays: Sequence[ArrayPlacement],
        drone: DroneProfile,
        *,
        speed_of_sound_m_s: float,
        mode: Literal["aim", "paper"] = "aim",
        aids: Aids = Aids(),
        config: TrackerConfig = TrackerConfig(),
    ) -> None:
        if mode not in ("aim", "paper"):
            raise TrackingError(f"Tracker: mode must be 'aim' or 'paper', got {mode!r}")
        if not arrays:
            raise TrackingError("Tracker: needs at least one array")
        ids = [a.id for a in arrays]
        if len(set(ids)) != len(ids):
            raise TrackingError(f"Tracker: array ids must be distinct, got {ids}")
        if not (isinstance(speed_of_sound_m_s, (int, float)) and 250.0 <= speed_of_sound_m_s <= 400.0):
            raise TrackingError(f"Tracker: speed_of_sound_m_s={speed_of_sound_m_s!r}, expected 250..400 m/s")
        self.mode = mode
        self.drone = drone
        self.c = float(speed_of_sound_m_s)
        self.aids = aids
        self.cfg = config
        if mode == "paper":
            mc = config.motion
            self._motion_cfg = MotionConfig(**{**mc.__dict__, "thrust_hint": False, "yaw_split": 0.0,
                                               "window_s": config.paper_motion_window_s})
        else:
            self._motion_cfg = config.motion
        cap = int(math.ceil(config.history_s / 0.05)) + 8
        # the shadow report and the level-drop rule read one running source level per array
        self._level_tests = config.los_shadow_db > 0 or config.los_drop_db > 0
        self.arrays = {a.id: _ArrayState(ArrayPose(a), config, mode, cap) for a in arrays}
        self._level_index = {a.id: k for k, a in enumerate(arrays)}
        # one source-level state per array and per path type (LoS / NLoS: an obstacle adds
        # its own, unknown, diffraction loss)
        self._n_level = 2 * len(arrays) if config.use_level else 0
        self.classifier = MotionClassifier(self._motion_cfg)
        self.calib = ThrustCalibration(drone)
        self.speed = SpeedIntegrator(drone, max_speed_m_s=config.max_speed_m_s)
        self.yaw = YawIntegrator()
        self._route = None if aids.route_m is None else np.asarray(aids.route_m, dtype=float)
        self._route_seg = 0
        self._route_cand = -1
        self._el_bias = _el_table(config.el_bias_table_deg, "el_bias_table_deg", min_rows=2)
        self._el_consider = _el_table(config.consider_el_bias_deg, "consider_el_bias_deg", min_rows=1)
        self._doa_bias_tables = (_el_table(config.consider_doa_az_bias_deg, "consider_doa_az_bias_deg", min_rows=1),
                                 _el_table(config.consider_doa_el_bias_deg, "consider_doa_el_bias_deg", min_rows=1))
        self._z_hold: float | None = None
        self._z_hold_sens: np.ndarray | None = None   # d z_hold / d b (AimFilter.track_biases)
        self._route_normals: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, float]] = {}
        # (segment, array id) -> azimuth, elevation and cos(elevation) of 41 points along the
        # segment seen from the array (fixed geometry: computed once, see _route_segment_from_bearings)
        self._route_dirs: dict[tuple[int, str], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._route_levels: dict[int, bool] = {}
        # distance along the route to each waypoint, and each segment's horizontal heading
        # (a unit vector; None for a vertical segment)
        self._route_cum = (None if self._route is None else
                           np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(self._route, axis=0), axis=1))])
        self._route_heading: list[np.ndarray | None] = [] if self._route is None else [
            _unit_or_none((b - a)[:2]) for a, b in zip(self._route[:-1], self._route[1:])]
        self._route_rr = np.eye(2) * config.route_sigma_m**2     # across a segment (two normals)
        self._route_rr3 = np.eye(3) * config.route_sigma_m**2    # at a segment's end (all three axes)
        self._el_moving_t: float | None = None
        self._leg_speed = 0.0
        self._leg_speeds = _RunningMedian(400)
        self._cruise_speed = 0.0             # ... of those in the middle half of a route segment
        self._cruise_speeds = _RunningMedian(400)
        # does the drone brake into the end of each route segment? (the route turns there by
        # more than 30 deg, or ends: a drone flying a mission stops at such a waypoint)
        self._route_brakes: list[bool] = [] if self._route is None else [
            k == len(self._route) - 2 or _turn_cos(self._route[k:k + 3]) < math.cos(math.radians(30.0))
            for k in range(len(self._route) - 1)]
        self._ceil_samples: deque[float] = deque(maxlen=config.ceiling_samples)
        self._echo_samples: deque[float] = deque(maxlen=config.ceiling_samples)
        self._seg_t = -math.inf           # when the route segment last advanced
        self._deaf_t0: float | None = None  # deaf on the route since (None: not deaf)
        self._dt = 0.05                     # the last window step (s)
        self._seg_left = False            # ... and the drone was heard flying along it since
        self._at_end_t: float | None = None  # the track reached the current segment's end then
        self._still_since: float | None = None
        self._still_at = np.zeros(3)
        self._dwells: list[float] = []    # observed pauses at route waypoints (s)
        self._dwell_s = 0.0               # ... their median
        self._lev_res = 0.0               # running level innovation of the LoS arrays (dB)
        self._img_used = False
        self._img_t = -math.inf           # last accepted ceiling-image bearing
        self._hold_quiet = 0
        # the acoustic a_z drives the prediction only in vertical flight: in hover a small
        # thrust-calibration error integrates into a height drift that a single array's
        # bearing turns into a range collapse (the track slides down its line of sight)
        self._az_input_classes = ("vertical",) if config.az_input_vertical_only else ("vertical", "hover")
        self._route_cand_n = 0
        # bookkeeping
        self._t_last: float | None = None
        self._n_updates = 0
        self._n_est = 0
        self._n_heard = 0
        self._first_heard: float | None = None
        self._last_heard: float | None = None
        self._last_los_t: float | None = None
        self._fix_t: float | None = None
        self._fix_source: str | None = None
        self._resets = 0
        self._notes: list[str] = []
        self._lines: deque[_Line] = deque(maxlen=400)
        self._z_rel = 0.0
        self._vz_rel = 0.0
        self._nlos_count = 0
        self._rejects = 0
        self._filter: AimFilter | None = None
        self._paper = None
        self._last_s = float("nan")
        self._motion: Motion = "hover"
        self._lost = False
        self._s_recent: deque[float] = deque(maxlen=5)
        self._gamma = 0.0
        self._single_run = 0
        self._alt: AimFilter | None = None
        self._nis = [0.0, 0.0]
        self._leg_spawned = False
        self._alt_t0 = 0.0
        self._alt_leg_done = False
        self._lev0: list[float] | None = None

    # ================================================================== public
    def update(self, t_s: float, observations: Sequence[Observation]) -> Estimate | None:
        t_h = self._check_input(t_s, observations)
        dt = 0.05 if self._t_last is None else max(t_h - self._t_last, 1e-3)
        self._t_last = t_h
        self._dt = dt
        self._n_updates += 1

        # ---- 1. per-array DoA bookkeeping
        per: list[tuple[_ArrayState, Observation, np.ndarray | None, DoaWindowStats | None, bool]] = []
        dropped: list[int] = []     # arrays whose level just fell by los_drop_db (index into per)
        for ob in observations:
            st = self.arrays[ob.array_id]
            u = self._doa_unit(ob)
            st.usable += self.cfg.el_bad_report_rate * ((0.0 if u is None else 1.0) - st.usable)
            # the source level at the filter's range, once per window for both level tests
            src = None
            if u is not None and self._filter is not None and self._level_tests and math.isfinite(ob.level_db):
                src = self._source_level_db(self._filter.position, st, ob)
                self._shadow_sample(st, src, dt, t_h)
            if u is None and self.cfg.weak_az:
                self._weak_push(st, t_h, ob)
            inlier = True
            if u is not None:
                inlier = st.hist.is_inlier(u) if self.cfg.use_iqr else True
                q = ob.doa.quality if ob.doa is not None else 0.0
                st.hist.push(t_h, u, q, ob.doa.sharpness if ob.doa else float("nan"), ob.level_db)
                st.n_seen += 1
                st.last_doa_t = t_h
            w_n = self.cfg.nlos.paper_window_s if self.mode == "paper" else self.cfg.nlos.window_s
            stats_n = st.hist.stats(w_n, t_h, self.cfg.bearing_sigma_rad)
            nlos = st.nlos.update(stats_n) if u is not None else st.nlos.nlos
            # an array whose elevation keeps disagreeing with the direct path's (a reflection
            # or a diffraction dominates) is NLoS too: its azimuth only is used
            nlos = nlos or (self.mode == "aim" and st.el_bad >= 0.5)
            if src is not None and not nlos and self._level_dropped(st, src, t_h):
                dropped.append(len(per))
            if u is not None and stats_n is not None and not nlos:
                st.n_los += 1
            if self._motion_cfg.window_s == w_n:
                stats_m = stats_n
            else:
                stats_m = st.hist.stats(self._motion_cfg.window_s, t_h, self.cfg.bearing_sigma_rad)
            per.append((st, ob, u if inlier else None, stats_m, nlos))
        recent_other = self.cfg.los_drop_other_s
        if dropped and any(t_h - e[0].lev_ok_t <= recent_other for k, e in enumerate(per) if k not in dropped):
            # another array hears the drone in LoS at its usual level (this window or a moment
            # ago: one outlier is no reason to trust the edge): the dropped ones heard it
            # round an edge (alone, an array's bearing is still the best there is). Neither its
            # bearing nor its smoothed azimuth (round a side edge, that is the edge's), nor its
            # DoA's stability (the edge's does not move) this window
            for k in dropped:
                st, ob = per[k][:2]
                per[k] = (st, ob, None, None, True)

        # ---- 2. BPF and dynamics
        best = None
        for ob in observations:
            if ob.bpf is not None and np.isfinite(ob.bpf.bpf_hz) and ob.bpf.bpf_hz > 0:
                if best is None or ob.bpf.quality > best.bpf.quality:
                    best = ob
        heard = best is not None
        s = sum_f2_hz2(best.bpf, self.drone.n_rotors) if heard else float("nan")
        if heard:
            self._n_heard += 1
            self._last_heard = t_h
            if self._first_heard is None:
                self._first_heard = t_h
            self._last_s = s
        n_peaks = best.bpf.n_peaks if heard else 0
        if heard and n_peaks == 0:
            n_peaks = 1

        # ---- 3. motion class
        stable = self._doa_stable(per)
        ratio = s / self.calib.s_hover_hz2 if heard else float("nan")
        if heard:
            table1 = classify_table1(n_peaks, stable if stable is not None else True)
            # hover calibration: Table 1 hover, and once calibrated also no thrust excess (a
            # slow climb far away keeps its DoA still but needs ~1-2 % more thrust)
            vr = self._motion_cfg.vertical_ratio
            calib_ok = not self.calib.calibrated or abs(ratio - 1) < vr
            if table1 == "hover" and stable is not None and calib_ok:
                self.calib.add_hover(s)
            hint_ratio = ratio if self.calib.calibrated else None
            el_mov = self._elevation_moving(per)
            if el_mov:
                self._el_moving_t = t_h
            track_moving = (self.mode == "aim" and self._filter is not None
                            and _speed_h(self._filter) > self.cfg.moving_track_speed_m_s)
            self._motion = self.classifier.update(n_peaks, stable, hint_ratio, self._azimuth_moving(per), el_mov,
                                                  track_moving, family_split(best.bpf))
            if (self.mode != "paper" and self.classifier.raw == "hover" and calib_ok
                    and all(u is None for st, ob, u, sm, nlos in per)):
                # no DoA at all (behind a shelf): the classifier's reading of the window, or
                # the hover before take-off never calibrated and the climb went unheard
                self.calib.add_hover(s)
        motion = self._motion

        # ---- dynamics integrators (used by acquisition and paper mode)
        a_z = 0.0
        if heard:
            if n_peaks < 2:
                a_z = vertical_accel_m_s2(s, self.calib.s_hover_hz2, self._vz_for_drag(), self.drone)
            self._s_recent.append(s)
            gamma = self._tilt() if n_peaks >= 2 else 0.0
        else:
            gamma = 0.0
        if motion in ("hover", "yaw"):
            self._vz_rel = 0.0
        elif motion == "horizontal":
            self._vz_rel = 0.0
        else:
            self._vz_rel += a_z * dt
        self._z_rel += self._vz_rel * dt
        # eq. 3 integrated whenever the rotors split (the tilt is measured whatever the class;
        # the DoA of a leg that has just started has not moved yet); reset in hover
        if heard and n_peaks >= 2:
            self._single_run = 0
            # uncalibrated, S_h is the profile's guess: a 1 % BPF error reads as a 10 deg tilt
            if self.calib.calibrated:
                self.speed.step(gamma, dt)
        elif heard:
            self._single_run += 1
            if self._single_run >= 5 and motion in ("hover", "vertical"):
                self.speed.reset()
        if (self.mode == "aim" and motion == "yaw" and self.speed.speed_m_s > self.cfg.yaw_max_speed_m_s):
            # a yaw keeps S = S_h (no tilt); rotors split *and* the drone tilted long enough
            # to gather speed: it is a horizontal leg whose DoA has not moved (yet)
            motion = self._motion = self.classifier.motion = "horizontal"
        if motion == "yaw" and heard:
            split = (best.bpf.peaks_hz[-1] - best.bpf.peaks_hz[0]) if n_peaks >= 2 else 0.0
            self.yaw.step(yaw_accel_rad_s2(best.bpf, self.drone, self.calib.thrust_constant), split, dt)

        # ---- 4. first fix
        if self._filter is None and self._paper is None:
            if not self._acquire(t_h, per, motion, heard):
                return None

        # ---- 5. filter
        if self.mode == "paper":
            est = self._paper_step(t_h, per, motion, heard, a_z, dt)
        else:
            est = self._aim_step(t_h, per, motion, heard, a_z, dt)
        self._n_est += 1
        return est

    def los_by_array(self) -> dict[str, bool]:
        """The LoS decision per array id after the last update: False when the array is NLoS
        (detector, or its elevation keeps disagreeing with the direct path's: the filter drops
        an array's elevation on a slow running share, the report on a faster one), or gave no
        usable DoA for ``los_doa_memory_s`` (a blocked array often hears no direction at all),
        or too few lately (``los_usable_share``: behind a low obstacle far away, a usable DoA
        comes through now and then), or its source level dropped (``los_shadow_db``: a path
        grazing an obstacle's edge keeps its direction, not its level)."""
        t = self._t_last if self._t_last is not None else -math.inf
        return {aid: bool(st.n_seen > 0 and not st.nlos.nlos and st.el_bad < 0.5 and st.el_bad_fast < 0.5
                          and t - st.last_doa_t <= self.cfg.los_doa_memory_s
                          and st.usable >= self.cfg.los_usable_share and not st.shadowed(self.cfg))
                for aid, st in self.arrays.items()}

    def summary(self) -> TrackerSummary:
        notes = list(self._notes)
        if self._n_heard == 0:
            notes.append("hear the drone: no BPF in any observation (silence or no drone)")
        if not self.calib.calibrated:
            notes.append("calibrate the thrust constant: the drone was never seen hovering; profile hover BPF used")
        for aid, st in self.arrays.items():
            if st.n_seen == 0:
                notes.append(f"use array {aid}: it delivered no DoA")
            elif st.n_los == 0:
                notes.append(f"get a LoS bearing from array {aid}: NLoS for the whole flight")
        if self._filter is None and self._paper is None:
            notes.append("make a first fix: no usable bearing and no take-off aid")
        if self._fix_source == "prior":
            notes.append(
                "observe the range: no climb/descent, no second array and no take-off aid before the timeout; "
                f"the first fix assumed {self.cfg.prior_height_m:g} m above the array plane"
            )
        n = max(self._n_updates, 1)
        return TrackerSummary(
            mode=self.mode,
            n_updates=self._n_updates,
            n_estimates=self._n_est,
            first_fix_t_s=self._fix_t,
            fix_source=self._fix_source,
            hover_calibrated=self.calib.calibrated,
            hover_windows=self.calib.n_windows,
            los_fraction={k: (v.n_los / v.n_seen if v.n_seen else 0.0) for k, v in self.arrays.items()},
            heard_fraction=self._n_heard / n,
            resets=self._resets,
            notes=tuple(dict.fromkeys(notes)),
        )

    # ================================================================== input
    def _check_input(self, t_s: float, observations: Sequence[Observation]) -> float:
        if not isinstance(t_s, (int, float)) or not math.isfinite(t_s):
            raise TrackingError(f"Tracker.update: t_s must be a finite number, got {t_s!r}")
        if self._t_last is not None and t_s < self._t_last - 1e-9:
            raise TrackingError(f"Tracker.update: time went backwards ({t_s:.3f} s after {self._t_last:.3f} s)")
        seen = set()
        for ob in observations:
            if not isinstance(ob, Observation):
                raise TrackingError(f"Tracker.update: expected Observation records, got {type(ob).__name__}")
            if ob.array_id not in self.arrays:
                raise TrackingError(
                    f"Tracker.update: unknown array id '{ob.array_id}' (known: {', '.join(self.arrays)})"
                )
            if ob.array_id in seen:
                raise TrackingError(f"Tracker.update: two observations from array '{ob.array_id}' in one update")
            seen.add(ob.array_id)
        return float(t_s)

    def _doa_unit(self, ob: Observation) -> np.ndarray | None:
        """The DoA as an array-frame unit vector, its elevation corrected for the ceiling
        reflection (``el_bias_table_deg``).

        A small array's beam is wide in elevation, so the ceiling's image source (same
        azimuth, much higher elevation) merges with the direct path and pulls the measured
        elevation UP where the direct path is low. On the paper-lab renders, through the
        current front end (echo cancellation included), the median bias is +0.7 deg at
        measured 6.5 deg, +1.2..1.7 at 8-10.5, +2.9..3.2 at 12.5-13.5, +0.9..1.2 at
        14.5-15.5, +0.5 at 17.5-20, ~0.3 above (16 LoS and PLoS flights of tuning seeds 0-3,
        18 790 windows, against truth). Range from elevation and height, r_h = dz / tan(el),
        is short by ~25 % at 10 m without the correction. The table maps the measured
        elevation to the median bias, which is subtracted (linear interpolation, 0 outside
        the table).

        Its limit: the bias depends on where the drone is, not only on the elevation
        measured. By true elevation it falls from +2.3 deg below 10 deg to +0.3..0.6 above
        11 deg, so a measured 12-13.5 deg is either a drone near 9.5 deg (+3) or one near
        12.5 deg (~0): a hover 6 m north-west of the array, at 12.5 deg, measures 12.3 deg
        and is corrected to 9.4 deg (a range 30 % long).
        """
        d = ob.doa
        if d is None or not (math.isfinite(d.azimuth_rad) and math.isfinite(d.elevation_rad)):
            return None
        if not (d.quality >= self.cfg.min_doa_quality):
            return None
        el = d.elevation_rad
        tab = self._el_bias
        if tab is not None:
            el = el - math.radians(_interp_scalar(math.degrees(el), tab[0], tab[1]))
        return unit_from_az_el(d.azimuth_rad, el)

    def _raw_unit(self, ob: Observation) -> np.ndarray | None:
        """The DoA as a unit vector whatever its quality (None when absent or not finite)."""
        d = ob.doa
        if d is None or not (math.isfinite(d.azimuth_rad) and math.isfinite(d.elevation_rad)):
            return None
        return unit_from_az_el(d.azimuth_rad, d.elevation_rad)

    def _sigma_xy(self, quality: float) -> float:
        return self.cfg.bearing_sigma_rad / math.sqrt(max(quality, 0.05))

    def _tilt(self) -> float:
        """Eq. 3 tilt from the mean S of the last few windows, less a noise floor.

        gamma = acos(S_h / S) rectifies noise (any S > S_h reads as tilt), so the excess
        S / S_h - 1 is reduced by ``tilt_noise_floor`` before the arccos.
        """
        excess = float(np.mean(self._s_recent)) / self.calib.s_hover_hz2 - 1.0
        excess = max(0.0, excess - self.cfg.tilt_noise_floor)
        self._gamma = math.acos(1.0 / (1.0 + excess))
        return self._gamma

    def _vz_for_drag(self) -> float:
        if self._filter is not None:
            return float(self._filter.velocity[2])
        return self._vz_rel

    def _doa_stable(self, per) -> bool | None:
        mc = self._motion_cfg
        los_stats = [sm for st, ob, u, sm, nlos in per if sm is not None and not nlos]
        if los_stats:
            return not any(sm.chi2_rate > mc.chi2_unstable and sm.rate_rad_s > mc.min_rate_rad_s for sm in los_stats)
        nl = [sm for st, ob, u, sm, nlos in per if sm is not None]
        if nl:
            return all(sm.spread_rad < mc.nlos_spread_rad for sm in nl)
        return None

    def _elevation_moving(self, per) -> bool | None:
        mc = self._motion_cfg
        los_stats = [sm for st, ob, u, sm, nlos in per if sm is not None and not nlos]
        if not los_stats:
            return None
        return any(sm.chi2_el > mc.chi2_el_moving and sm.rate_el_rad_s > 2 * mc.min_rate_rad_s
                   and sm.resid_ratio < mc.smooth_resid_ratio for sm in los_stats)

    def _azimuth_moving(self, per) -> bool | None:
        mc = self._motion_cfg
        los_stats = [sm for st, ob, u, sm, nlos in per if sm is not None and not nlos]
        if not los_stats:
            # NLoS only: a reflected or diffracted path keeps the azimuth's trend, noisier
            nl = [sm for st, ob, u, sm, nlos in per if sm is not None]
            if not nl:
                return None
            return any(sm.chi2_az > mc.chi2_az_moving and sm.rate_az_rad_s > 2 * mc.min_rate_rad_s for sm in nl)
        return any(sm.chi2_az > mc.chi2_az_moving and sm.rate_az_rad_s > mc.min_rate_rad_s for sm in los_stats)

    # ================================================================== acquisition
    def _acquire(self, t_h: float, per, motion: Motion, heard: bool) -> bool:
        cfg = self.cfg
        if not heard and self._first_heard is None:
            return False
        if self.aids.takeoff_m is not None:
            p0 = np.asarray(self.aids.takeoff_m, dtype=float)
            self._start(t_h, p0, np.diag([0.05, 0.05, 0.05]) ** 2, "takeoff aid")
            return True
        if motion == "horizontal":
            self._lines.clear()  # the displacement of a horizontal leg is not known yet
        for st, ob, u, sm, nlos in per:
            if u is None or nlos or st.hist.n < 6:   # no IQR protection before a few samples
                continue
            u_site = st.pose.to_site(u)
            e_az, e_el = tangent_basis(u)
            sxy = self._sigma_xy(ob.doa.quality)
            self._lines.append(_Line(t_h, st.pose.centre_m, u_site, st.pose.to_site(e_az), st.pose.to_site(e_el),
                                     sxy, sxy / max(abs(float(u[2])), 0.05), self._z_rel,
                                     st.pose.rotation, u[:2].copy(), sxy))
        while self._lines and self._lines[0].t_s < t_h - 8.0:
            self._lines.popleft()
        fix = self._batch_fix()
        if fix is not None:
            p, cov = fix
            if float(np.sqrt(np.linalg.eigvalsh(cov).max())) < cfg.fix_sigma_m:
                n_arr = len({tuple(l.centre) for l in self._lines})
                self._start(t_h, p, cov, "triangulation" if n_arr > 1 else "eq. 6 (climb/descent)")
                return True
        if self._first_heard is not None and t_h - self._first_heard >= cfg.acquire_timeout_s:
            return self._prior_fix(t_h, per)
        return False

    def _batch_fix(self) -> tuple[np.ndarray, np.ndarray] | None:
        """The first fix from the buffered LoS bearing lines (see the module docstring).

        Each line i (array centre c_i, measured u_i, tangent basis, sigmas) was seen when the
        drone was at ``p_now + (0, 0, z_rel_i - z_now)`` (vertical displacement from the
        acoustic a_z; horizontal motion clears the buffer). Several arrays: weighted least
        squares of the perpendicular misses (triangulation, shifted origins). One array: the
        cost is not convex in range (a point close to the array explains any bearing
        change), so the range is profiled instead: p(r) = c + r u_now on a log grid, cost
        J(r) = sum of squared in-plane residuals |u_xy,pred - u_xy,meas|^2 / sigma_xy^2 (the
        planar array's own noise model; eq. 6 in vector form over all pairs at once), sigma_r from the curvature at the minimum; rejected when the minimum
        sits on the grid's edge or the profile is too flat.
        """
        if len(self._lines) < 10:
            return None
        z_now = self._z_rel
        lines = list(self._lines)
        off = np.array([[0.0, 0.0, l.z_rel - z_now] for l in lines])
        c = np.array([l.centre for l in lines])
        eaz = np.array([l.e_az / l.s_az for l in lines])
        eel = np.array([l.e_el / l.s_el for l in lines])
        centres = {tuple(x) for x in c}
        if len(centres) > 1:
            o = c - off
            w = np.einsum("ki,kj->kij", eaz, eaz) + np.einsum("ki,kj->kij", eel, eel)
            r = np.full(len(lines), 3.0)
            keep = np.ones(len(lines), bool)
            for it in range(4):
                if it >= 2:   # drop lines that miss by more than 4 sigma, then re-solve
                    chi = np.einsum("ki,kij,kj->k", rel, wr, rel)
                    keep = chi < 16.0
                    if keep.sum() < 6:
                        return None
                wr = w / (r**2)[:, None, None] * keep[:, None, None]
                a = wr.sum(0)
                if np.linalg.cond(a) > 1e9:
                    return None
                p = np.linalg.solve(a, np.einsum("kij,kj->i", wr, o))
                rel = p[None, :] - o
                r = np.maximum(np.linalg.norm(rel, axis=1), 0.3)
            u = np.array([l.u for l in lines])
            if np.any((rel * u).sum(1)[keep] <= 0):
                return None
            return p, np.linalg.inv(a) * 4.0   # lines are not independent over time: inflate
        # ---- one array: profile the range along the current bearing
        if np.ptp(off[:, 2]) < 0.2:
            return None
        u_now = np.array([l.u for l in lines[-5:]]).mean(0)
        u_now /= np.linalg.norm(u_now)
        grid = np.geomspace(0.5, 40.0, 160)
        p = c[0][None, :] + grid[:, None] * u_now[None, :]                     # (G, 3)
        d = p[:, None, :] + off[None, :, :] - c[None, :, :]                    # (G, K, 3)
        rot = np.array([l.rot for l in lines])
        d = np.einsum("kji,gkj->gki", rot, d)                                   # to each array frame
        d /= np.linalg.norm(d, axis=2, keepdims=True)
        uxy = np.array([l.uxy for l in lines])
        sxy = np.array([l.sxy for l in lines])
        cost = ((((d[:, :, :2] - uxy[None]) / sxy[None, :, None]) ** 2).sum(2)).sum(1)
        k = int(np.argmin(cost))
        if k <= 1 or k >= grid.size - 2 or min(cost[0], cost[-1]) - cost[k] < 25.0:
            return None
        r0, r1, r2 = grid[k - 1 : k + 2]
        j0, j1, j2 = cost[k - 1 : k + 2]
        # parabola through three points: curvature -> sigma_r (J = chi^2: sigma^2 = 2 / J'')
        den = (r0 - r1) * (r0 - r2) * (r1 - r2)
        a2 = (r2 * (j1 - j0) + r1 * (j0 - j2) + r0 * (j2 - j1)) / den
        if a2 <= 0:
            return None
        sig_r = math.sqrt(1.0 / a2) * 2.0          # x2: correlated lines
        r_best = r1
        e_perp = np.eye(3) - np.outer(u_now, u_now)
        cov = np.outer(u_now, u_now) * sig_r**2 + e_perp * (self.cfg.bearing_sigma_rad * r_best) ** 2
        return c[0] + r_best * u_now, cov

    def _prior_fix(self, t_h: float, per) -> bool:
        cfg = self.cfg
        cand = [(st, u, nlos) for st, ob, u, sm, nlos in per if u is not None]
        if not cand:
            return False
        cand.sort(key=lambda c: c[2])  # LoS first
        st, u, nlos = cand[0]
        if u[2] > 0.1:
            r = cfg.prior_height_m / u[2]
        else:
            r = cfg.prior_range_m
        u_site = st.pose.to_site(u)
        p = st.pose.centre_m + r * u_site
        cov = np.outer(u_site, u_site) * cfg.prior_sigma_m**2 + np.eye(3) * (0.1 * r) ** 2
        self._start(t_h, p, cov, "prior")
        return True

    def _start(self, t_h: float, p: np.ndarray, cov: np.ndarray, source: str) -> None:
        r = min(float(np.linalg.norm(p - st.pose.centre_m)) for st in self.arrays.values())
        t_e = t_h - r / self.c
        if self._fix_t is not None:
            self._resets += 1
        else:
            self._fix_t = t_e
        self._fix_source = source
        p0 = np.zeros((6, 6))
        p0[:3, :3] = cov
        p0[3:, 3:] = np.eye(3) * 0.3**2
        x0 = np.r_[p, 0.0, 0.0, 0.0]
        if self.mode == "paper":
            from aim_mav.tracking.paper_filter import PaperFilter

            self._paper = PaperFilter(p, cov, t_e, self.drone, self.cfg,
                                      poses=[st.pose for st in self.arrays.values()])
        else:
            self._filter = self._new_filter(x0, p0, t_e)
        self._lost = False
        self._lines.clear()
        self._z_hold = float(p[2]) if source != "takeoff aid" else None
        self._z_hold_sens = None
        self._hold_quiet = 0

    def _new_filter(self, x0: np.ndarray, p0: np.ndarray, t_e: float) -> AimFilter:
        f = AimFilter(x0, p0, t_e, n_level=self._n_level, mirror=self.cfg.ceiling_model)
        if len(self.arrays) > 1:     # the reported covariance's DoA-bias terms (_reported_cov)
            f.track_biases(2 * len(self.arrays))
        return f

    def _bias_columns(self, st: _ArrayState) -> int:
        """The first of the array's two DoA-bias columns (azimuth, elevation) in d x / d b."""
        return 2 * self._level_index[st.pose.id]

    def _doa_bias(self, f: AimFilter, st: _ArrayState, u: np.ndarray | None) -> tuple[int, np.ndarray] | None:
        """How an update with this array's DoA moves with its biases, for ``f``'s d x / d b:
        a bearing at the array-frame unit vector ``u``, or (``u`` None) an azimuth alone. None
        where the filter does not carry the biases (one array: nothing computed)."""
        if f.bias_sensitivity is None:
            return None
        return self._bias_columns(st), doa_bias_jacobian(u)

    # ================================================================== aim step
    def _emission_epoch(self, t_h: float, p: np.ndarray, per) -> tuple[float, dict[str, float]]:
        ranges = {st.pose.id: _norm3(p - st.pose.centre_m) for st, *_ in per}
        if not ranges:
            ranges = {k: _norm3(p - st.pose.centre_m) for k, st in self.arrays.items()}
        r_ref = min(ranges.values())
        return t_h - r_ref / self.c, ranges

    def _aim_step(self, t_h: float, per, motion: Motion, heard: bool, a_z: float, dt: float) -> Estimate:
        """One update of the default filter, plus the radial-sign hypothesis of one-array legs.

        With a single array in LoS, a horizontal leg's velocity along the line of sight is
        observed only in magnitude (the acoustic speed) and, weakly, through the elevation
        change: its sign is ambiguous. When such a leg has gathered speed, a second filter
        with the radial velocity mirrored is run beside the first; the accumulated
        normalised innovation (bearing NIS) decides, and if the mirror wins the estimate
        jumps (``reset_counter``).
        """
        cfg = self.cfg
        f = self._filter
        assert f is not None
        t_e, ranges = self._emission_epoch(t_h, f.position, per)
        t_e = max(t_e, f.t_s + 1e-4)
        n_los = sum(1 for st, ob, u, sm, nlos in per if u is not None and not nlos)
        # ---- radial-sign hypothesis
        if motion != "horizontal":
            self._leg_spawned = False
        elif self._alt is not None and not self._leg_spawned and self._alt_leg_done:
            self._resolve_alt(force=True)    # a new leg: settle the previous one's sign first
            f = self._filter
        if motion != "horizontal" and self._alt is not None:
            self._alt_leg_done = True
        if (motion == "horizontal" and self._alt is None and not self._leg_spawned and n_los == 1
                and len(self.arrays) == 1 and float(np.hypot(*f.velocity[:2])) > 0.5):
            self._leg_spawned = True
            self._alt = self._mirror(f, per)
            self._alt_t0 = t_h
            self._alt_leg_done = False
            self._nis = [0.0, 0.0]
            self._lev0 = None
        # the two hypotheses stay on one bearing line at different ranges, so they are kept
        # (through hover too) until the elevation and the level decide, at most hypothesis_max_s
        if self._alt is not None and t_h - self._alt_t0 > cfg.hypothesis_max_s:
            self._resolve_alt(force=True)
        used_los, nis = self._filter_update(f, t_h, t_e, ranges, per, motion, heard, count=True)
        if self._alt is not None:
            _, nis_alt = self._filter_update(self._alt, t_h, t_e, ranges, per, motion, heard, count=False)
            self._nis[0] += nis + self._level_nis(f, per, 0)
            self._nis[1] += nis_alt + self._level_nis(self._alt, per, 1)
            self._resolve_alt(force=False)
            f = self._filter
        if used_los:
            self._nlos_count = 0
            self._last_los_t = t_h
        # ---- divergence: LoS bearings consistently gated out -> re-acquire from scratch
        if self._rejects >= cfg.reinit_after_rejects and self._route is None:
            self._rejects = 0
            self._notes.append(f"hold the track at t={t_h:.2f} s: LoS bearings rejected for "
                               f"{cfg.reinit_after_rejects} windows, re-acquired")
            self._reacquire_from(t_h, per, f)
            f = self._filter
        return self._estimate(t_e, f.position, f.velocity, f.P[:6, :6], motion, per, used_los)

    def _peer_source_level(self, t_h: float) -> float | None:
        """The median running source level of the arrays that hear the drone in LoS at their
        own reference (warmed up, not shadowed, not NLoS, a DoA within the last 0.5 s); None
        without any, or with ``los_shadow_peers`` off."""
        cfg = self.cfg
        if not cfg.los_shadow_peers:
            return None
        peers = [st.lev_fast for st in self.arrays.values()
                 if st.lev_n >= cfg.los_shadow_warmup and not st.shadowed(cfg) and not st.nlos.nlos
                 and t_h - st.last_doa_t <= 0.5]
        return float(np.median(peers)) if peers else None

    def _shadow_sample(self, st: _ArrayState, src: float, dt: float, t_h: float) -> None:
        """One window of the level tests: the source level ``src`` (``level + 20 log10 r`` at
        the filter's range), its running mean, and a slower mean of that (time constant
        ``los_shadow_ref_s``, ten times longer while shadowed: a shadow starts with a step of
        >= 4.8 dB, which the slow mean must not follow; the rotors' own loudness changes in
        a climb or a turn, which both means follow). An array's first window starts its
        reference at the other arrays' LoS source level when there is one
        (:meth:`_peer_source_level`): heard first round an edge, it is shadowed from then on."""
        cfg = self.cfg
        if st.lev_n == 0:
            st.lev_fast = st.lev_ref = src
            peer_db = self._peer_source_level(t_h)
            if peer_db is not None:
                st.lev_ref, st.lev_peer = peer_db, True
        st.lev_n += 1
        st.lev_fast += cfg.los_shadow_rate * (src - st.lev_fast)
        tau = cfg.los_shadow_ref_s * (10.0 if st.shadowed(cfg) else 1.0)
        st.lev_ref += min(dt / tau, 1.0) * (st.lev_fast - st.lev_ref)

    def _level_dropped(self, st: _ArrayState, src: float, t_h: float) -> bool:
        """Has this array's source level just fallen ``los_drop_db`` below its LoS reference?

        A path that has just gone round an edge keeps a LoS-looking DoA (it points at the
        edge) but loses >= 4.8 dB at once (Maekawa at grazing incidence); the shadow test's
        running mean takes half a second to see it, and the filter, meanwhile, is pulled
        toward the edge. A step: the state holds for ``los_drop_s`` at most after the last
        window at the reference level, and until the level is back within half of the fall
        (one window's scatter must not let an edge bearing through). What the caller does
        with it: see :meth:`update` (only while another array is heard at its level).

        Before its own warm-up an array has no LoS level to fall from; heard first below the
        other arrays' source level (its reference started from theirs, ``los_shadow_peers``),
        it counts as dropped while shadowed: a path round an edge, its DoA at the edge and
        steady (its first full bearing had thrown a warehouse track 1.9 m along the aisle
        another array hears along its ray)."""
        cfg = self.cfg
        if st.lev_n < cfg.los_shadow_warmup:
            return st.lev_peer and st.shadowed(cfg)
        if cfg.los_drop_db <= 0:
            return False
        drop = st.lev_ref - src
        recent = t_h - st.lev_ok_t <= cfg.los_drop_s
        st.lev_dropped = recent and drop > (0.5 if st.lev_dropped else 1.0) * cfg.los_drop_db
        if drop < cfg.los_drop_db and not st.lev_dropped:
            st.lev_ok_t = t_h
        return st.lev_dropped

    def _source_level_db(self, p: np.ndarray, st: _ArrayState, ob: Observation) -> float:
        """The level the drone would have at 1 m: ``level + 20 log10 r`` at position ``p``
        (r >= 0.3 m), less the rotors' loudness term; against the filter's source-level
        state it is the level innovation, against its own running mean the shadow test."""
        r = max(_norm3(p - st.pose.centre_m), 0.3)
        return ob.level_db - self._level_thrust_db() + 20.0 * math.log10(r)

    def _level_thrust_db(self) -> float:
        """Rotor loudness grows with speed; ``level_db_per_thrust_decade`` x log10(S / S_h)."""
        k = self.cfg.level_db_per_thrust_decade
        if k == 0.0 or not np.isfinite(self._last_s):
            return 0.0
        return k * math.log10(max(self._last_s, 1.0) / self.calib.s_hover_hz2)

    def _level_nis(self, f: AimFilter, per, k: int) -> float:
        """Spherical spreading as radial evidence: the level change since the hypothesis was
        spawned against -20 log10(r / r0) of the hypothesis' own range (sigma ``level_sigma_db``)."""
        for st, ob, u, sm, nlos in per:
            if u is None or nlos or not np.isfinite(ob.level_db):
                continue
            r = _norm3(f.position - st.pose.centre_m)
            if self._lev0 is None:
                self._lev0 = [ob.level_db, r, r]
                return 0.0
            r0 = self._lev0[1 + k]
            pred = -20.0 * math.log10(max(r, 0.1) / max(r0, 0.1))
            d = (ob.level_db - self._lev0[0]) - pred
            return min(d * d / self.cfg.level_sigma_db**2, self.cfg.gate_chi2)
        return 0.0

    def _mirror(self, f: AimFilter, per) -> AimFilter:
        st = next(st for st, ob, u, sm, nlos in per if u is not None and not nlos)
        r = f.position - st.pose.centre_m
        r[2] = 0.0
        n = float(np.linalg.norm(r))
        x = f.x.copy()
        if n > 1e-6:
            r /= n
            v = x[3:6]
            x[3:6] = v - 2.0 * (v @ r) * r
        alt = f.copy()
        alt.ekf.x[:, 0] = x
        return alt

    def _resolve_alt(self, *, force: bool) -> None:
        d = self._nis[1] - self._nis[0]
        if not force and abs(d) < self.cfg.hypothesis_chi2:
            return
        if d < 0:              # the mirrored hypothesis explains the bearings better
            self._filter = self._alt
            self._resets += 1
        self._alt = None

    def _filter_update(self, f: AimFilter, t_h: float, t_e: float, ranges, per, motion: Motion, heard: bool, *,
                       count: bool) -> tuple[bool, float]:
        cfg = self.cfg
        if motion in ("hover", "yaw"):
            q_h, q_v = cfg.q_still, cfg.q_still
        elif motion == "horizontal":
            # the full density whatever the tilt: forward flight shows one BPF family (the
            # split is ~1.5 % at 1 m/s), so eq. 3's tilt reads ~0 while the drone accelerates
            # to its leg speed, and a density from it made the filter lag a fast leg by metres
            q_h, q_v = cfg.q_still + cfg.q_horizontal, (cfg.q_vertical if self._level_climb() else cfg.q_still)
        else:
            q_h, q_v = cfg.q_still, cfg.q_vertical
        if (cfg.nlos_climb and motion == "vertical"
                and not any(u is not None and not nlos for st, ob, u, sm, nlos in per)):
            # no bearing to follow: the acoustic a_z (eq. 4) is the climb, and the process
            # noise is its error (a few 0.01 m/s^2), not an unknown climb's acceleration
            q_v = cfg.q_still
        if heard and motion in self._az_input_classes:
            a_in = vertical_accel_m_s2(self._last_s, self.calib.s_hover_hz2, float(f.velocity[2]), self.drone)
        else:
            a_in = 0.0
        dt_pred = t_e - f.t_s
        f.predict(t_e, q_h=q_h, q_v=q_v, q_level=cfg.level_walk_db2_s, a_z_m_s2=a_in)

        # ---- bearings from LoS arrays
        used_los = False
        any_los_obs = False
        nis_sum = 0.0
        used_az = False
        self._img_used = False
        # some array hears the drone steadily in LoS this window (its DoA window stats exist;
        # an array without them is never that array itself)
        steady_los = any(u is not None and not nlos and sm is not None for st, ob, u, sm, nlos in per)
        for st, ob, u, sm, nlos in per:
            if u is None or nlos:
                continue
            any_los_obs = True
            r_i = ranges.get(st.pose.id, 1.0)
            dt_i = (t_h - r_i / self.c) - t_e
            if cfg.el_gate_deg > 0 and self._elevation_off(f, st, u):
                # the elevation is not the direct path's (ceiling reflection, diffraction over
                # an obstacle): keep the azimuth only
                if count:
                    st.el_bad += cfg.el_bad_rate * (1.0 - st.el_bad)
                    st.el_bad_fast += cfg.el_bad_report_rate * (1.0 - st.el_bad_fast)
                    self._ceiling_sample(f, st, u)
                if self._ceiling_update(f, st, u, ob.doa.quality, dt_i):
                    used_az = True
                    continue
                used_az |= self._unit_azimuth_update(f, st, u, dt_i, cfg.reflect_az_sigma_rad)
                continue
            if count:
                st.el_bad -= cfg.el_bad_rate * st.el_bad
                st.el_bad_fast -= cfg.el_bad_report_rate * st.el_bad_fast
            if ((cfg.sporadic_az_only and sm is None and steady_los)
                    or (cfg.shadow_az_only and len(self.arrays) > 1 and st.shadowed(cfg))):
                # A path round an obstacle keeps the azimuth better than the elevation, and
                # that elevation pulls the range; where other arrays hold the range, keep the
                # azimuth. Two signs of such a path: the array is heard only now and then (too
                # few DoAs in the motion window for its IQR fences and trend: the edge of its
                # view, where a path bent round a rack's end comes and goes; its first bearing
                # after a gap flung a warehouse track 2.5 m along the aisle at 5 m/s), while
                # another hears the drone steadily; or its source level sits below its LoS
                # reference (over a rack's top, or grazing its end; a hover at a waypoint slid
                # 2.5 m along the route toward such a bent ray). At a site of one array the
                # elevation is the range cue, and the level there also moves with range and
                # thrust: the turn flights lost 0.15 m with the level rule
                used_az |= self._unit_azimuth_update(f, st, u, dt_i, cfg.shadow_az_sigma_rad)
                continue
            z, hx, h, rr = f.bearing_terms(st.pose.centre_m, st.pose.rotation, u, dt_i,
                                           self._sigma_xy(ob.doa.quality))
            nis = f.update_terms(z, hx, h, rr, gate_chi2=cfg.gate_chi2,     # (updates only inside the gate)
                                 bias=self._doa_bias(f, st, u))
            nis_sum += min(nis, cfg.gate_chi2)
            if nis > cfg.gate_chi2:
                if count:
                    st.rejects += 1
                    # (not while the ceiling image places the drone, nor for an array none of
                    # whose bearings was ever accepted: a LoS-looking DoA far off is then a
                    # wall's image, not the filter's error)
                    if (st.rejects % cfg.inflate_after_rejects == 0 and t_h - self._img_t > 2.0
                            and st.n_accepted > 0):
                        # a LoS array keeps disagreeing: the filter is overconfident, not the
                        # array (an outlier does not last this long): widen P and listen again
                        self._widen(f)
                continue
            if count:
                st.rejects = 0
                st.n_accepted += 1
            used_los = True
            if self._n_level and np.isfinite(ob.level_db):
                k_lev = 2 * self._level_index[st.pose.id]
                if count and f.level_init[k_lev]:
                    # running mean of the level innovation: a held height that is wrong (a
                    # climb flown as a level leg) shows as a steady level disagreement
                    res = self._source_level_db(f.position, st, ob) - float(f.x[6 + k_lev])
                    self._lev_res += cfg.hold_level_rate * (res - self._lev_res)
                f.level(k_lev, st.pose.centre_m, ob.level_db - self._level_thrust_db(),
                        cfg.level_meas_sigma_db, cfg.gate_chi2)
        if used_los and count and cfg.ceiling_echo and f.i_mirror >= 0:
            self._echo_update(f, per)
        if count:
            if any_los_obs and not used_los:
                self._rejects += 1
            elif used_los:
                self._rejects = 0
        recent_los = used_los or (self._last_los_t is not None and t_h - self._last_los_t < cfg.speed_los_memory_s)
        if not used_los:
            p = f.P
            p[:3, :3] += np.eye(3) * cfg.q_coast_pos * max(dt_pred, 0.0)
            # NLoS arrays: the azimuth of the IQR-smoothed DoA only (a path over the obstacle
            # or via the ceiling keeps the azimuth, not the elevation), de-weighted and gated
            if not used_az:
                for st, ob, u, sm, nlos in per:
                    if not nlos:
                        continue
                    r_i = ranges.get(st.pose.id, 1.0)
                    dt_i = (t_h - r_i / self.c) - t_e
                    if count and u is not None:
                        self._ceiling_sample(f, st, u)
                    # the image test needs no quality floor: its gate is on the image's own
                    # prediction, and behind an obstacle the GCC quality stays low
                    u_img = u if u is not None else self._raw_unit(ob)
                    ok = u_img is not None and self._ceiling_update(f, st, u_img, ob.doa.quality, dt_i)
                    if sm is None:
                        continue
                    if not ok:
                        ok = self._unit_azimuth_update(f, st, sm.smoothed_unit, dt_i, cfg.nlos_az_sigma_rad)
                    if count and u is not None and cfg.el_gate_deg > 0:
                        # does the elevation come back to the direct path's? (el_bad decays)
                        off = self._elevation_off(f, st, u, count_run=False)
                        st.el_bad += cfg.el_bad_rate * ((1.0 if off else 0.0) - st.el_bad)
                        st.el_bad_fast += cfg.el_bad_report_rate * ((1.0 if off else 0.0) - st.el_bad_fast)
                    used_az |= ok and st.el_bad >= 0.5 and not st.nlos.nlos
            if not used_az and cfg.weak_az:
                for st, ob, u, sm, nlos in per:
                    if u is None and sm is None:
                        r_i = ranges.get(st.pose.id, 1.0)
                        self._weak_update(f, st, t_h, (t_h - r_i / self.c) - t_e, count)
            if used_az:
                p[:3, :3] -= np.eye(3) * cfg.q_coast_pos * max(dt_pred, 0.0)
            # the NLoS level still follows spreading, offset by the obstacle's loss
            for st, ob, u, sm, nlos in per:
                if self._n_level and nlos and sm is not None and np.isfinite(sm.median_level_db):
                    f.level(2 * self._level_index[st.pose.id] + 1, st.pose.centre_m,
                            sm.median_level_db - self._level_thrust_db(), cfg.level_nlos_sigma_db, cfg.gate_chi2)

        if count and motion == "horizontal" and (used_los or used_az):
            # the speed of the legs flown with a direction measured (a deaf stretch's own
            # dead-reckoned speed, or a catch-up after one, must not feed back): the median
            vh = _speed_h(f)
            if vh > 0.3:
                self._leg_speed = float(self._leg_speeds.add(vh))
                if self._route is not None and 0.25 < self._segment_fraction(f.position) < 0.75:
                    # in the middle half of a route segment: cruising, not accelerating or braking
                    self._cruise_speed = float(self._cruise_speeds.add(vh))

        # ---- motion pseudo-measurements (only with a LoS DoA: without one the class rests on
        # a DoA jumping between reflected paths, and a wrong ZUPT stops a moving track; the
        # filter then coasts at constant velocity, the height held -- but a climb or descent
        # the thrust says is under way flies on the acoustic a_z, ``nlos_climb``)
        # (a LoS-looking DoA that keeps being gated out -- a wall's image source -- is not one)
        any_los = any(u is not None and not nlos and st.rejects < cfg.inflate_after_rejects
                      for st, ob, u, sm, nlos in per)
        if heard and not any_los and not self._img_used:
            if not self._nlos_climbing(f, motion):
                f.zero_velocity((2,), cfg.level_sigma_m_s)
            if self._route is None or self._leg_speed <= 0.2:
                # no route to follow (or no leg speed to follow it at yet): the track must not
                # run away at a stale velocity. While some array hears a DoA (a weak azimuth, a
                # ceiling image) a weak pull of v_xy to 0 is the range prior its azimuth-only
                # coast rests on (it is what lets the ceiling's height be learnt from the first
                # image bearings). With no DoA at all that pull stopped the track within 0.5 s
                # and held its sigma at 0.8 m while the drone flew 5 m on: there v_xy relaxes
                # instead (Ornstein-Uhlenbeck), and the covariance grows with what is not known
                if any(ob.doa is not None for st, ob, u, sm, nlos in per):
                    f.zero_velocity((0, 1), cfg.coast_damp_sigma_m_s)
                else:
                    f.decay_velocity((0, 1), math.exp(-max(dt_pred, 0.0) / cfg.coast_tau_s),
                                     cfg.coast_speed_sigma_m_s)
        elif heard:
            still_raw = self.classifier.raw in ("hover", "yaw")
            if motion in ("hover", "yaw") and still_raw and abs(a_in) < cfg.zupt_max_accel_m_s2:
                f.zero_velocity((0, 1, 2), cfg.zupt_sigma_m_s)
            elif motion in ("hover", "yaw"):
                pass   # the class is about to change (hysteresis) or the sound says it accelerates
            elif motion == "horizontal":
                if not self._level_climb():
                    f.zero_velocity((2,), cfg.level_sigma_m_s)
                # the acoustic speed fixes |v| but not its direction: without recent LoS
                # bearings it would push the track along a wrong heading, so it waits
                vxy = f.velocity[:2]
                sv = math.sqrt(max(f.P[3, 3] + f.P[4, 4], 0.0))
                if (self.speed.speed_m_s > 0.2 and recent_los and math.hypot(vxy[0], vxy[1]) > 1.5 * sv
                        and len(self.arrays) <= cfg.speed_max_site_arrays):
                    # (only where one array leaves the radial speed open: eq. 3 reads the tilt
                    # of a single BPF family, biased low in forward flight, 1.6 m/s for 2 m/s.
                    # With several arrays in LoS it slowed fast warehouse legs that the bearings
                    # tracked, and with one, a leg on its line of sight, the others' weak
                    # azimuths, levels and the route do better: it held the track behind)
                    f.speed(self.speed.speed_m_s, cfg.speed_sigma_m_s + 0.25 * self.speed.speed_m_s)
            elif (motion == "vertical" and self._el_moving_t is not None and self._t_last - self._el_moving_t < 1.0
                  and not self._route_level()):
                # v_xy = 0 only when a LoS DoA shows the climb's pattern (elevation alone
                # moving): a thrust excess alone is also what a tilted, accelerating
                # horizontal flight shows. Not on a level leg of the route: a leg flown along
                # an array's line of sight shows that pattern too (warehouse renders: a 2 m/s
                # leg read "vertical" for a second, stopped 2.5 m behind the drone)
                f.zero_velocity((0, 1), cfg.level_sigma_m_s)

        # ---- height hold (level flight keeps its altitude)
        if (heard and cfg.height_hold_sigma_m > 0 and not math.isfinite(self.aids.altitude_at(t_e))
                and not self._route_level()):
            self._height_hold(f, per, motion, count)
        # ---- aids
        self._apply_aids(t_e, f, per, count)
        # ---- open side: a planar array cannot tell above from below its plane (DESIGN.md,
        # "Directions"); the drone is on the open side of every array that hears it
        for st, ob, u, sm, nlos in per:
            if u is None and sm is None:
                continue
            n = st.pose.normal_site
            side = float(n @ (f.position - st.pose.centre_m))
            if side < 0.0:
                f.ekf.x[0:3, 0] -= 2.0 * side * n
                f.ekf.x[3:6, 0] -= 2.0 * float(n @ f.ekf.x[3:6, 0]) * n
                # ---- physical bound on speed (an indoor drone): clamp the mean, keep the covariance
        v = f.ekf.x[3:6, 0]
        vh = math.hypot(v[0], v[1])
        if vh > cfg.max_speed_m_s:
            f.ekf.x[3:5, 0] *= cfg.max_speed_m_s / vh
        return used_los, nis_sum

    def _nlos_climbing(self, f: AimFilter, motion: Motion) -> bool:
        """Without a LoS DoA, is this a climb or descent to fly on the acoustic a_z rather than
        hold the height? The vertical class, or a v_z above ``nlos_vz_keep_m_s`` (a climb heard
        starting goes on until its braking is heard); not while moving faster than
        ``nlos_climb_max_vh_m_s`` (a thrust excess is then eq. 3's tilt), nor on a level leg
        of the route."""
        cfg = self.cfg
        return (cfg.nlos_climb and _speed_h(f) < cfg.nlos_climb_max_vh_m_s and not self._route_level()
                and (motion == "vertical" or abs(float(f.velocity[2])) > cfg.nlos_vz_keep_m_s))

    def _widen(self, f: AimFilter) -> None:
        """Widen P by ``inflate_factor`` for a measurement that keeps disagreeing, unless a
        position sigma is ``inflate_max_sigma_m`` already: such a filter is not overconfident,
        and what it still rejects is a wall's image. (Each inflation had grown the sigma
        along a route 4x, to the 30 m cap, while the route held the cross-route one.)"""
        if float(np.diag(f.P)[:3].max()) < self.cfg.inflate_max_sigma_m**2:
            _inflate(f, self.cfg.inflate_factor)

    def _level_disagrees(self) -> bool:
        """The running level innovation is beyond ``hold_release_level_db`` (0: never)."""
        return 0 < self.cfg.hold_release_level_db < abs(self._lev_res)

    def _level_climb(self) -> bool:
        """A horizontal leg whose height hold the level released (``hold_release_level_db``):
        it may be climbing or descending, so it gets q_vertical and no v_z = 0; the bearings
        and the level then move the height (a climb flown as level slid down its line of
        sight)."""
        return self.cfg.level_climb and self._z_hold is None and self._level_disagrees()

    def _reacquire_from(self, t_h: float, per, f: AimFilter) -> None:
        """Keep the range, snap the position onto the current LoS bearing (a jump: reset_counter)."""
        for st, ob, u, sm, nlos in per:
            if u is None or nlos:
                continue
            # the azimuth only (the elevation may be a reflection's): same height and horizontal
            # range, turned to the measured azimuth
            d = f.position - st.pose.centre_m
            r = float(np.linalg.norm(d))
            rh = math.hypot(float(d[0]), float(d[1]))
            u_site = st.pose.to_site(u)
            az = math.atan2(float(u_site[1]), float(u_site[0]))
            p = np.array([st.pose.centre_m[0] + rh * math.cos(az), st.pose.centre_m[1] + rh * math.sin(az),
                          float(f.position[2])])
            cov = np.eye(3) * (0.1 * r) ** 2
            x0 = np.r_[p, 0.0, 0.0, 0.0]
            p0 = np.zeros((6, 6))
            p0[:3, :3] = cov
            p0[3:, 3:] = np.eye(3) * 0.5**2
            self._filter = self._new_filter(x0, p0, f.t_s)
            if f.mirror_z is not None:
                self._filter.init_mirror(f.mirror_z, math.sqrt(f.P[f.i_mirror, f.i_mirror]))
            self._resets += 1
            return

    def _elevation_off(self, f: AimFilter, st: _ArrayState, u: np.ndarray, *, count_run: bool = True) -> bool:
        """Is the measured elevation more than ``el_gate_deg`` from the filter's (while the
        filter itself knows its elevation to better than a third of that)?"""
        dx, dy, dz = (st.pose.rotation.T @ (f.position - st.pose.centre_m)).tolist()
        rh = math.hypot(dx, dy)
        r = max(math.hypot(rh, dz), 0.1)
        el_pred = math.atan2(dz, rh)
        el_meas = math.asin(max(-1.0, min(1.0, float(u[2]))))
        e_el = np.array([-math.sin(el_pred) * dx / max(rh, 1e-6), -math.sin(el_pred) * dy / max(rh, 1e-6),
                         math.cos(el_pred)])
        e_site = st.pose.rotation @ e_el
        sig_el = math.sqrt(max(float(e_site @ f.P[:3, :3] @ e_site), 0.0)) / r
        gate = math.radians(self.cfg.el_gate_deg)
        if abs(el_meas - el_pred) > gate and sig_el < gate / 3.0:
            # a steady disagreement is the filter's fault (a missed climb), not a reflection:
            # widen P so the elevation can pull it back
            st.el_off_run += 1 if count_run else 0
            if count_run and st.el_off_run % self.cfg.el_off_inflate == 0:
                self._widen(f)
                # ... and the held height may be what is wrong (a climb flown as a level leg)
                self._z_hold = None
                self._hold_quiet = 0
            return True
        st.el_off_run = 0
        # an indoor drone flies below the ceiling: an elevation that puts it higher than
        # max_height_m above the array at the filter's horizontal range is a reflection
        return rh > 1.0 and rh * math.tan(el_meas) > self.cfg.max_height_m

    def _ceiling_sample(self, f: AimFilter, st: _ArrayState, u: np.ndarray) -> None:
        """One sample of the ceiling's height from an elevation well above the direct path's,
        while the filter knows its position (``ceiling_cal_sigma_m``): the measured ray meets
        the vertical through the filter's position at the image height z_i = 2 z_c - z, so
        z_c = (z_i + z) / 2. The mirror height is the median of the newest samples once
        ``ceiling_min_samples`` agree (median absolute deviation below ``ceiling_max_mad_m``)."""
        cfg = self.cfg
        if not cfg.ceiling_model or f.mirror_z is not None:
            return
        p = f.position
        if not self._position_sure(f):
            return
        us = st.pose.to_site(u)
        d = p - st.pose.centre_m
        rh = math.hypot(float(d[0]), float(d[1]))
        uh = math.hypot(float(us[0]), float(us[1]))
        if rh < 1.0 or uh < 0.05 or us[2] <= 0.0:
            return
        el_meas = math.atan2(float(us[2]), uh)
        if el_meas - math.atan2(float(d[2]), rh) < math.radians(self.cfg.el_gate_deg):
            return
        z_img = float(st.pose.centre_m[2]) + rh * float(us[2]) / uh
        zc = 0.5 * (z_img + float(p[2]))
        if not (zc > float(p[2]) + 0.3 and zc > float(st.pose.centre_m[2]) + 1.0 and zc < 50.0):
            return
        self._ceil_samples.append(zc)
        med = self._settled_median(self._ceil_samples, cfg.ceiling_max_mad_m)
        if med is not None:  # (f has no mirror yet: see above)
            f.init_mirror(med, cfg.ceiling_init_sigma_m)
            if self._alt is not None and self._alt.mirror_z is None:
                self._alt.init_mirror(med, cfg.ceiling_init_sigma_m)

    def _position_sure(self, f: AimFilter) -> bool:
        """The filter knows its position well enough to learn the ceiling's height from it
        (rms sigma per axis within ``ceiling_cal_sigma_m``)."""
        return float(np.sqrt(max(np.trace(f.P[:3, :3]), 0.0) / 3.0)) <= self.cfg.ceiling_cal_sigma_m

    def _settled_median(self, samples: deque[float], max_mad_m: float) -> float | None:
        """The median of the newest height samples once ``ceiling_min_samples`` of them agree
        (median absolute deviation below ``max_mad_m``), else None."""
        if len(samples) < self.cfg.ceiling_min_samples:
            return None
        a = np.asarray(samples)
        med = float(np.median(a))
        return med if float(np.median(np.abs(a - med))) < max_mad_m else None

    def _ceiling_update(self, f: AimFilter, st: _ArrayState, u: np.ndarray, quality: float, dt_i: float) -> bool:
        """A full bearing update on the ceiling image of the filter's position (gated), once
        the mirror height is known; False when unknown, below the filter, or gated out."""
        zc = f.mirror_z
        if zc is None or zc <= float(f.position[2]) + 0.1:
            return False
        z, hx, h, rr = f.image_bearing_terms(st.pose.centre_m, st.pose.rotation, u, dt_i,
                                             self.cfg.ceiling_sigma_scale * self._sigma_xy(quality))
        gate = self.cfg.gate_chi2 if quality >= self.cfg.min_doa_quality else self.cfg.az_gate_chi2
        if f.update_terms(z, hx, h, rr, gate_chi2=gate) > gate:
            return False
        self._img_used = True
        self._img_t = self._t_last
        return True

    def _ceiling_delays(self, st: _ArrayState, ob: Observation) -> list[float]:
        """The delays (s) of the window's echoes that come from the ceiling: from the direct
        sound's azimuth (``ceiling_echo_az_deg``), from higher up (``ceiling_echo_rise``) and
        as a plane wave (``ceiling_echo_rms_s``). Only for an array facing up (the test reads
        "higher" as a shorter in-plane part)."""
        cfg = self.cfg
        if ob.doa is None or not ob.echoes or st.pose.normal_site[2] < 0.99:
            return []
        u = ob.doa.unit_xyz
        hd = math.hypot(float(u[0]), float(u[1]))
        if hd < 1e-6:
            return []
        cos_max = math.cos(math.radians(cfg.ceiling_echo_az_deg))
        out = []
        for e in ob.echoes:
            he = math.hypot(*e.unit_xy)
            if (e.rms_s < cfg.ceiling_echo_rms_s and hd - he > cfg.ceiling_echo_rise
                    and (e.unit_xy[0] * u[0] + e.unit_xy[1] * u[1]) > cos_max * he * hd):
                out.append(e.delay_s)
        return out

    def _echo_update(self, f: AimFilter, per) -> None:
        """The ceiling's echo delay as a range measurement, per LoS array facing up.

        From a floor array a far drone's elevation carries little range (0.1 deg is 0.12 m
        at 10 m); the delay of its ceiling echo, ``|p' - a| - |p - a|`` with p' the drone's
        image at ``2 z_c - z``, changes by ~0.2 m per metre of range there. The delay also
        moves with the ceiling's height z_c (x1.2 at 10 m: a height 0.1 m off is ~0.6 m of
        range), so z_c is the mirror state, learnt: from the first echoes while the filter
        knows its position (``ceiling_cal_sigma_m``; the median of ``ceiling_min_samples``
        heights agreeing within ``ceiling_echo_max_mad_m``), then along with the position by
        every update. One update per array and window, the ceiling echo nearest the
        prediction, gated."""
        cfg = self.cfg
        for st, ob, u, sm, nlos in per:
            if u is None or nlos:
                continue
            delays = self._ceiling_delays(st, ob)
            if not delays:
                continue
            if f.mirror_z is None:
                self._echo_sample(f, st.pose.centre_m, delays)
                if f.mirror_z is None:
                    continue
            pred, h = f.echo_delay_terms(st.pose.centre_m)
            meas = min((t * self.c for t in delays), key=lambda m: abs(m - pred))
            f.update_terms(np.array([[meas]]), np.array([[pred]]), h, np.array([[cfg.ceiling_echo_sigma_m ** 2]]),
                           gate_chi2=cfg.ceiling_echo_gate_chi2)

    def _echo_sample(self, f: AimFilter, a: np.ndarray, delays: list[float]) -> None:
        """Heights of the ceiling from echo delays at the array at ``a`` while the filter knows
        its position: ``|p' - a| = c T + |p - a|`` gives
        ``2 z_c - z - a_z = sqrt((c T + |p - a|)^2 - r_h^2)``."""
        cfg = self.cfg
        if not self._position_sure(f):
            return
        p = f.position
        d = p - a
        dist = float(np.linalg.norm(d))
        rh2 = float(d[0] ** 2 + d[1] ** 2)
        grad = None
        for t in delays:
            ri = t * self.c + dist
            q = ri ** 2 - rh2
            if q > 0.0:
                self._echo_samples.append(0.5 * (math.sqrt(q) + float(p[2]) + float(a[2])))
                # d z_c / d p at this sample (for the state's covariance with the position)
                grad = np.zeros(f.n)
                grad[:3] = (ri * d / dist - np.array([d[0], d[1], 0.0])) / (2.0 * math.sqrt(q))
                grad[2] += 0.5
        med = self._settled_median(self._echo_samples, cfg.ceiling_echo_max_mad_m) if grad is not None else None
        if med is not None:
            f.init_mirror_from(med, grad, cfg.ceiling_echo_init_sigma_m)
            if self._alt is not None and self._alt.mirror_z is None:
                self._alt.init_mirror(med, float(np.sqrt(f.P[f.i_mirror, f.i_mirror])))

    def _weak_push(self, st: _ArrayState, t_h: float, ob: Observation) -> None:
        """Keep the azimuth of a DoA below the quality floor (the newest ``weak_window_s``)."""
        d = ob.doa
        if d is not None and math.isfinite(d.azimuth_rad) and math.isfinite(d.elevation_rad):
            st.weak.append((t_h, float(d.azimuth_rad)))
        self._weak_prune(st, t_h)

    def _weak_prune(self, st: _ArrayState, t_h: float) -> None:
        while st.weak and st.weak[0][0] < t_h - self.cfg.weak_window_s:
            st.weak.popleft()

    def _weak_azimuth(self, st: _ArrayState, t_h: float) -> tuple[float, float] | None:
        """(median azimuth, its sigma) of the weak DoAs of the last ``weak_window_s``, or None
        when too few or too scattered. Circular: deviations from the mean direction."""
        cfg = self.cfg
        self._weak_prune(st, t_h)   # (this window may have pushed none: an IQR outlier)
        n = len(st.weak)
        if n < cfg.weak_min_n:
            return None
        az = np.fromiter((a for _, a in st.weak), float, n)
        mean = circular_mean_sum(az)
        q25, q50, q75 = np.percentile(wrap_pi(az - mean), (25.0, 50.0, 75.0))
        iqr = float(q75 - q25)
        if iqr > math.radians(cfg.weak_max_iqr_deg):
            return None
        # the median's rms is 1.25 sigma / sqrt(n), sigma = IQR / 1.349; doubled because the
        # medians of successive updates share most of their windows
        return mean + float(q50), max(cfg.nlos_az_sigma_rad, 1.85 * iqr / math.sqrt(n))

    def _weak_update(self, f: AimFilter, st: _ArrayState, t_h: float, dt_i: float, count: bool) -> None:
        """A gated azimuth update from the weak DoAs' median, every ``weak_update_every``
        windows. On a route, ``weak_relock_n`` rejections in a row whose ray meets the current
        or the next segment mean the dead-reckoned progress along the route is what is wrong
        (the drone paused, or flew slower, while deaf): the track snaps to that point."""
        cfg = self.cfg
        if count:
            st.weak_k += 1
        if st.weak_k < cfg.weak_update_every:
            return
        weak = self._weak_azimuth(st, t_h)
        if weak is None:
            return
        st.weak_k = 0
        az, sigma = weak
        if self._azimuth_update(f, st, az, dt_i, sigma):
            st.weak_rej = 0
            return
        if self._route is None:
            return
        hit = self._route_ray_point(st.pose, az, sigma, f.position)
        if hit is not None and hit[0] != self._route_seg:
            # (a path round an obstacle's corner that meets the next segment far ahead; along
            # the current one a track held at a waypoint, or stuck, may lag by many metres)
            _, _, foot, k = _route_normal(self._route, f.position, self._route_seg)
            if self._route_progress(hit[0], hit[1]) - self._route_progress(k, foot) > cfg.weak_relock_ahead_m:
                hit = None
        if hit is None:
            st.weak_rej = 0
            return
        st.weak_rej += 1
        if st.weak_rej < cfg.weak_relock_n:
            return
        st.weak_rej = 0
        seg, p, along_sigma = hit
        t = self._route[seg + 1] - self._route[seg]
        t = t / max(_norm3(t), 1e-9)
        tt = np.outer(t, t)
        f.set_kinematics(p, t * float(f.velocity @ t),
                         tt * along_sigma**2 + (np.eye(3) - tt) * cfg.route_sigma_m**2, np.eye(3) * 0.5**2)
        if count:  # (the route's progress is the counted hypothesis' alone)
            if seg != self._route_seg:
                self._enter_segment(seg)
            self._resets += 1

    def _route_progress(self, k: int, foot: np.ndarray) -> float:
        """Distance along the route to ``foot``, a point on segment ``k``."""
        return float(self._route_cum[k]) + _norm3(foot - self._route[k])

    def _route_ray_point(self, pose: ArrayPose, az_rad: float, sigma_rad: float, f_pos: np.ndarray
                         ) -> tuple[int, np.ndarray, float] | None:
        """Where the horizontal ray at azimuth ``az_rad`` (array frame) from ``pose`` meets the
        current or the next level route segment (plan view, within the segment): (segment,
        point, sigma along the segment for ``sigma_rad``), the hit nearest ``f_pos``; None
        when neither is met or the ray grazes the segment."""
        route = self._route
        c = pose.centre_m
        d = pose.to_site(np.array([math.cos(az_rad), math.sin(az_rad), 0.0]))[:2]
        best = None
        for k in range(self._route_seg, min(self._route_seg + 2, route.shape[0] - 1)):
            a, b = route[k], route[k + 1]
            ab = (b - a)[:2]
            L = math.hypot(float(ab[0]), float(ab[1]))
            if L < 1e-6 or abs(float(b[2] - a[2])) > 0.05 * L:
                continue
            # c + r d = a + s ab
            m = np.array([[d[0], -ab[0]], [d[1], -ab[1]]])
            det = float(np.linalg.det(m))
            sin_inc = abs(det) / L
            if sin_inc < 0.25:
                continue
            r, s_ab = np.linalg.solve(m, (a - c)[:2])
            if r <= 0.0 or not (-0.05 <= s_ab <= 1.05):
                continue
            p = a + min(max(float(s_ab), 0.0), 1.0) * (b - a)
            dist = _norm3(p - f_pos)
            if best is None or dist < best[0]:
                best = (dist, k, p, sigma_rad * float(r) / sin_inc)
        return None if best is None else best[1:]

    def _azimuth_update(self, f: AimFilter, st: _ArrayState, az_rad: float, dt_i: float, sigma_rad: float) -> bool:
        z, hx, h, rr = f.azimuth_terms(st.pose.centre_m, st.pose.rotation, az_rad, dt_i, sigma_rad)
        return f.update_terms(z, hx, h, rr, gate_chi2=self.cfg.az_gate_chi2,
                              bias=self._doa_bias(f, st, None)) <= self.cfg.az_gate_chi2

    def _unit_azimuth_update(self, f: AimFilter, st: _ArrayState, u: np.ndarray, dt_i: float, sigma_rad: float) -> bool:
        """:meth:`_azimuth_update` with the azimuth of the array-frame DoA unit vector ``u``."""
        return self._azimuth_update(f, st, math.atan2(float(u[1]), float(u[0])), dt_i, sigma_rad)

    def _height_hold(self, f: AimFilter, per, motion: Motion, count: bool) -> None:
        """Indoor drones hold their altitude between climbs: outside vertical flight the
        height is held at the value it had when the drone last settled (``height_hold_sigma_m``).

        With one array this is what fixes the range, r_h = dz / tan(el): without it a level
        leg's bearing drift is explained most cheaply by a short range and a slow drone, and
        the track slides down its line of sight toward the array. The hold is released while
        the class is vertical, while the sound says the drone accelerates vertically (mean
        thrust ratio of the last windows, eq. 4), and while a LoS array sees only its
        elevation move (the signature of a climb), and while the level keeps disagreeing with
        spherical spreading at the filter's range (``hold_release_level_db``: a climb flown
        while moving, held level, is explained by a range too short); it is soft
        (``height_hold_sigma_m``) so that the level and the elevation can move the height.
        It re-engages at the filter's height after
        ``height_hold_settle`` quiet windows.
        """
        cfg = self.cfg
        if count:
            s_mean = float(np.mean(self._s_recent)) if self._s_recent else self._last_s
            a_z = vertical_accel_m_s2(s_mean, self.calib.s_hover_hz2, float(f.velocity[2]), self.drone)
            el_only = False
            for st, ob, u, sm, nlos in per:
                if sm is not None and not nlos and sm.chi2_el > cfg.hold_chi2_el and sm.chi2_az < self._motion_cfg.chi2_az_moving:
                    el_only = True
            quiet = (motion != "vertical" and abs(a_z) < cfg.hold_release_accel_m_s2 and not el_only
                     and not self._level_disagrees())
            if not quiet:
                self._z_hold = None
                self._hold_quiet = 0
            else:
                self._hold_quiet += 1
                if self._z_hold is None and self._hold_quiet >= cfg.height_hold_settle:
                    self._z_hold = float(f.position[2])
                    # the height held is the filter's, biases and all (_reported_cov)
                    sens = f.bias_sensitivity
                    self._z_hold_sens = None if sens is None else sens[2].copy()
        if self._z_hold is not None:
            f.altitude(self._z_hold, cfg.height_hold_sigma_m, bias_row=self._z_hold_sens)

    def _segment_normal(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        """:func:`_route_normal` of the current segment alone, its normals cached; and whether
        ``p`` lies beyond either end of the segment (the foot is then that end)."""
        n1, n2, ab, _ = self._segment_geometry()
        s = self._segment_fraction(p)
        return n1, n2, self._route[self._route_seg] + min(max(s, 0.0), 1.0) * ab, not 0.0 <= s <= 1.0

    def _segment_geometry(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
        """The current route segment's two normals, its vector ``ab`` and ``|ab|^2`` (cached)."""
        seg = self._route_seg
        cached = self._route_normals.get(seg)
        if cached is None:
            n1, n2, _, _ = _route_normal(self._route, self._route[seg], seg, span=1)
            ab = self._route[seg + 1] - self._route[seg]
            cached = self._route_normals[seg] = (n1, n2, ab, max(float(ab @ ab), 1e-12))
        return cached

    def _segment_fraction(self, p: np.ndarray) -> float:
        """How far along the current route segment ``p`` projects (0 at its start, 1 at its end)."""
        _, _, ab, ab2 = self._segment_geometry()
        return float((p - self._route[self._route_seg]) @ ab) / ab2

    def _route_segment_from_bearings(self, per, f_pos: np.ndarray) -> None:
        """Advance the route segment from the LoS bearings (not from the filter position).

        A single array's range is its weak direction (and the ceiling reflection biases the
        elevation up, i.e. the range short), so "the segment nearest the estimate" keeps a
        track on the leg it was on after the drone turned a corner: the bearing of the next
        leg also crosses the current one, closer to the array. Instead each of the segments
        ``seg, seg+1`` is scored by the smallest angular distance between the measured
        direction and the directions to points along the segment (azimuth at full weight,
        elevation at ``1 / route_el_deweight``, NLoS arrays by their smoothed azimuth alone)
        once the estimate has come within ``route_advance_m`` (or 30 % of its length) of the
        current segment's end, along the segment (past the end counts). The squared misses are
        summed over the arrays, each capped at ``route_vote_cap_rad``: a reflection that fits
        the next leg at 5 deg and this one at 10 must not outvote a direct bearing that fits
        this one at 0.5 deg and the next at 5. The next segment that wins
        ``route_hold_windows`` windows in a row becomes the current one (progress is monotonic).
        """
        route = self._route
        seg = self._route_seg
        hi = min(seg + 2, route.shape[0] - 1)
        if hi - seg < 2:
            return
        # the drone must have flown most of the current segment first (an azimuth alone fits
        # the far leg as well as the near one)
        a, b = route[seg], route[seg + 1]
        ab = b - a
        L = max(_norm3(ab), 1e-6)
        along = float((f_pos - a) @ ab) / L          # may exceed L: past the end
        if L - along > max(self.cfg.route_advance_m, 0.3 * L):
            self._route_cand, self._route_cand_n = -1, 0
            return
        scores = np.zeros(hi - seg)
        n_b = 0
        zc = self._filter.mirror_z if self._filter is not None else None
        for st, ob, u, sm, nlos in per:
            mirror = False
            if nlos:
                u_raw = u if u is not None else self._raw_unit(ob)
                if zc is not None and u_raw is not None:
                    # the ceiling's image of the route, azimuth and elevation
                    u, el_w, mirror = u_raw, self.cfg.route_el_deweight, True
                elif sm is None:
                    continue
                else:
                    # NLoS: the smoothed azimuth only
                    u, el_w = sm.smoothed_unit, 1e3
            elif u is None:
                continue
            else:
                el_w = self.cfg.route_el_deweight
            az_m = math.atan2(float(u[1]), float(u[0]))
            el_m = math.asin(max(-1.0, min(1.0, float(u[2]))))
            sc = np.array([self._route_miss2(k, st.pose, az_m, el_m, el_w, zc if mirror else None)
                           for k in range(seg, hi)])
            if sc.min() > self.cfg.route_max_miss_rad**2:
                continue        # points at neither segment: a wall's image, not the drone
            if self.cfg.route_vote_cap_rad > 0:
                # a bearing that fits neither segment well says little about which one it is:
                # capped, one array's reflection cannot outvote another's direct fit
                np.minimum(sc, self.cfg.route_vote_cap_rad**2, out=sc)
            n_b += 1
            scores += sc
        if n_b == 0:
            if along >= L - 0.1 and seg + 1 < route.shape[0] - 1:
                # deaf: dead-reckoned to the end (the route holds the track there, it no
                # longer passes it)
                self._enter_segment(seg + 1)
            return
        k_best = seg + int(np.argmin(scores))
        if k_best == seg and along >= L - 0.5 and self._route_turns_back(seg):
            # the route turns back on itself here (an out-and-back leg): the bearings fit
            # the return leg exactly as well as this one, all the way back, so reaching
            # the end is what advances
            k_best = seg + 1
        if k_best <= seg:
            self._route_cand, self._route_cand_n = -1, 0
            return
        if k_best == self._route_cand:
            self._route_cand_n += 1
        else:
            self._route_cand, self._route_cand_n = k_best, 1
        if self._route_cand_n >= self.cfg.route_hold_windows:
            self._enter_segment(k_best)

    def _enter_segment(self, k: int) -> None:
        """Route segment ``k`` becomes the current one, no candidate; its start time is now, or
        when the track reached the waypoint if that was earlier (a pause at a corner begins on
        arrival, and a segment recognised late must not hold the track there for a whole pause
        more)."""
        self._route_seg = k
        self._seg_t = self._t_last if self._at_end_t is None else min(self._t_last, self._at_end_t)
        self._at_end_t = None
        self._seg_left = False
        self._route_cand, self._route_cand_n = -1, 0

    def _route_turns_back(self, k: int) -> bool:
        """Does route segment ``k + 1`` run back along segment ``k`` (within ~25 deg)?"""
        return _turn_cos(self._route[k:k + 3]) < -0.9

    def _route_miss2(self, k: int, pose: ArrayPose, az_m: float, el_m: float, el_w: float,
                     mirror_z_m: float | None) -> float:
        """The squared angular distance (rad^2) from the direction (``az_m``, ``el_m``; array
        frame) to the nearest of route segment ``k``'s points (or their ceiling images), its
        azimuth part scaled by cos(elevation) and its elevation part divided by ``el_w``."""
        az, el, cos_el = self._route_directions(k, pose, mirror_z_m)
        daz = (az - az_m + np.pi) % (2 * np.pi) - np.pi
        e2 = (daz * cos_el) ** 2 + ((el - el_m) / el_w) ** 2
        return float(e2.min())

    def _route_directions(self, k: int, pose: ArrayPose, mirror_z_m: float | None
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Azimuth, elevation and cos(elevation) (array frame) of 41 points along route segment
        ``k`` seen from ``pose``, or of their images in the ceiling at ``mirror_z_m``; the
        direct ones are cached (the geometry is fixed)."""
        key = (k, pose.id)
        if mirror_z_m is None and key in self._route_dirs:
            return self._route_dirs[key]
        route = self._route
        s = np.linspace(0.0, 1.0, 41)
        pts = route[k][None, :] + s[:, None] * (route[k + 1] - route[k])[None, :]
        if mirror_z_m is not None:
            pts[:, 2] = 2.0 * mirror_z_m - pts[:, 2]
        d = (pts - pose.centre_m) @ pose.rotation     # array frame
        rh = np.hypot(d[:, 0], d[:, 1])
        az = np.arctan2(d[:, 1], d[:, 0])
        el = np.arctan2(d[:, 2], np.maximum(rh, 1e-6))
        out = (az, el, np.cos(el))
        if mirror_z_m is None:
            self._route_dirs[key] = out
        return out

    def _route_level(self) -> bool:
        """Is the drone on a level leg of a route aid? (the route then gives the height, and a
        held height -- perhaps of a climb that was not heard -- must not fight it)"""
        if self._route is None:
            return False
        seg = self._route_seg
        level = self._route_levels.get(seg)
        if level is None:
            d = self._route[seg + 1] - self._route[seg]
            level = self._route_levels[seg] = abs(float(d[2])) < 0.05 * max(float(np.linalg.norm(d)), 1e-6)
        return level

    def _route_dwell_watch(self, f: AimFilter) -> None:
        """Learn how long the drone pauses at a route waypoint, from the waypoints it was heard
        at: a stretch of horizontal speed below 0.25 m/s that ends (above 0.5 m/s) within
        1.5 m of an interior waypoint is one pause."""
        t = self._t_last
        vh = _speed_h(f)
        r = self._route
        if vh < 0.25:
            if self._still_since is None:
                self._still_since = t
                self._still_at = f.position.copy()
            return
        if vh > 0.5 and self._still_since is not None:
            # a corner between two level legs (a climb at a waypoint is not a pause), the
            # pause begun and ended there
            for k in range(1, r.shape[0] - 1):
                a, b = r[k] - r[k - 1], r[k + 1] - r[k]
                if (abs(a[2]) < 0.5 * np.linalg.norm(a) and abs(b[2]) < 0.5 * np.linalg.norm(b)
                        and np.linalg.norm(r[k] - f.position) < 1.5 and np.linalg.norm(r[k] - self._still_at) < 1.5):
                    self._dwells.append(min(t - self._still_since, 10.0))
                    self._dwell_s = float(np.median(self._dwells))
                    break
            self._still_since = None

    def _flies_along_segment(self, f: AimFilter) -> bool:
        """Does the track fly along the current route segment, away from its start, at more
        than 0.5 m/s, no faster than the legs are flown (1.5 x their speed + 0.5 m/s), and
        ``route_left_min_m`` or more along it? (Arriving at a corner, the velocity points
        along the previous segment; a bearing that flings the velocity for a window is no
        drone leaving the waypoint, nor is a track drifting off it along the next leg, which
        biased elevations of an array whose ray runs along that leg do.)"""
        s = self._route_heading[self._route_seg]
        if s is None:
            return False
        if self._segment_fraction(f.position) * math.sqrt(self._segment_geometry()[3]) < self.cfg.route_left_min_m:
            return False
        along = float(f.velocity[0] * s[0] + f.velocity[1] * s[1])
        v_max = 1.5 * (self._cruise_speed or self._leg_speed) + 0.5 if self._leg_speed > 0.2 else math.inf
        return 0.5 < along and _speed_h(f) <= v_max

    def _apply_aids(self, t_e: float, f: AimFilter, per, count: bool) -> None:
        """Altitude and route aids on ``f``. The route's progress (segment, pauses) is one
        state for both radial-sign hypotheses: only the counted one (``count``) moves it, or
        a mirrored hypothesis dead-reckoned past a corner would pull the other onto the
        next leg."""
        cfg = self.cfg
        z_alt = self.aids.altitude_at(t_e)
        if math.isfinite(z_alt):
            f.altitude(z_alt, cfg.altitude_sigma_m)
        if self._route is not None:
            deaf = not any(u is not None or (sm is not None and nlos) for st, ob, u, sm, nlos in per)
            if count:
                if self._at_end_t is None and _norm3(f.position - self._route[self._route_seg + 1]) < 0.5:
                    self._at_end_t = self._t_last      # arrived at the waypoint (within 0.5 m)
                self._route_segment_from_bearings(per, f.position)
                if not deaf:
                    self._route_dwell_watch(f)
                    self._seg_left |= self._flies_along_segment(f)
            dwell = self._dwell_s
            if count and not deaf:
                self._deaf_t0 = None
            elif count and self._deaf_t0 is None:
                self._deaf_t0 = self._t_last
            if deaf and self._leg_speed > 0.2:
                self._widen_progress(f)
            if deaf and self._leg_speed > 0.2 and self._t_last - self._seg_t < dwell and not self._seg_left:
                # deaf at a waypoint: the drone pauses there as long as it did at the
                # waypoints it was heard at (unless it was heard leaving already: a segment
                # recognised late, once the drone flew it, is no pause)
                f.zero_velocity((0, 1), cfg.route_speed_sigma_m_s)
            elif deaf and self._leg_speed > 0.2:
                # no DoA at all (deep NLoS): the drone follows its route; keep it moving along
                # the current segment at the legs' cruise speed
                _, _, d, d2 = self._segment_geometry()
                n = math.sqrt(d2)
                if n > 1e-6 and abs(d[2]) < 0.5 * n:
                    h = np.zeros((2, f.n))
                    h[0, 3], h[1, 4] = 1.0, 1.0
                    f.update_linear(self._route_dr_speed(f.position) * d[:2] / n, h,
                                    np.eye(2) * cfg.route_speed_sigma_m_s**2)
            n1, n2, foot, beyond = self._segment_normal(f.position)
            if beyond:
                # before the segment's start or past its end: the route's nearest point is
                # that end, along the segment too (a corner's biased azimuths had pulled the
                # track up to 2 m along the next leg's line, backwards, while the drone paused)
                h = np.zeros((3, f.n))
                h[:, :3] = np.eye(3)
                f.update_linear(foot, h, self._route_rr3)
            else:
                h = np.zeros((2, f.n))
                h[0, :3], h[1, :3] = n1, n2
                f.update_linear(np.array([n1 @ foot, n2 @ foot]), h, self._route_rr)

    def _route_dr_speed(self, p: np.ndarray) -> float:
        """Deaf on a route, the speed dead-reckoned along the current segment from ``p``.

        The legs' cruise speed: the median horizontal speed over the middle halves of the
        segments flown with a direction measured (the median over whole legs, ``_leg_speed``,
        until there is one). The whole-leg median counts the acceleration from each waypoint
        and the braking into the next: on the warehouse renders, 2 m/s legs with 4 s ramps,
        it read 1.7 m/s and the track lagged ~1 m along the deaf aisle of region B. Into a
        waypoint where the route turns, the drone brakes: the speed is at most
        ``sqrt(2 a d)`` (a = ``route_brake_m_s2``, d the distance to go along the segment),
        but at least 0.3 m/s, so the track still reaches the waypoint.
        """
        v = self._cruise_speed or self._leg_speed
        k = self._route_seg
        heading = self._route_heading[k]
        if self._route_brakes[k] and heading is not None:
            togo = max(float((self._route[k + 1][:2] - p[:2]) @ heading), 0.0)
            v = min(v, max(math.sqrt(2.0 * self.cfg.route_brake_m_s2 * togo), 0.3))
        return v

    def _widen_progress(self, f: AimFilter) -> None:
        """Deaf on a route, the progress along it is dead-reckoned from the legs' cruise speed
        and the pauses learnt. Its error is that speed's error (``route_speed_sigma_m_s``)
        held all along, and a pause that ends early or late: the along-route sigma grows as
        ``route_speed_sigma_m_s`` times the time deaf. The speed pseudo-measurements, one a
        window as if their errors were independent, would otherwise hold it at a few tenths
        of a metre while the track ran metres ahead of a drone that had stopped."""
        s = self._route_heading[self._route_seg]
        if s is None:
            return
        age = self._t_last - (self._deaf_t0 if self._deaf_t0 is not None else self._t_last)
        grow = self.cfg.route_speed_sigma_m_s**2 * (age**2 - max(age - self._dt, 0.0) ** 2)
        f.P[:2, :2] += grow * np.outer(s, s)

    # ================================================================== paper step
    def _paper_step(self, t_h: float, per, motion: Motion, heard: bool, a_z: float, dt: float) -> Estimate:
        pf = self._paper
        t_e, ranges = self._emission_epoch(t_h, pf.position, per)
        t_e = max(t_e, pf.t_s + 1e-4)
        los_obs = [(st, ob, u if u is not None else self._doa_unit(ob), sm) for st, ob, u, sm, nlos in per
                   if (u is not None or (not self.cfg.use_iqr and self._doa_unit(ob) is not None)) and not nlos]
        swapped = pf.step(t_e, motion=motion, heard=heard, a_z_m_s2=a_z if motion == "vertical" else 0.0,
                          speed_m_s=self.speed.speed_m_s, accel_m_s2=self.speed.accel_m_s2,
                          yaw_abs_rad=self.yaw.angle_rad,
                          # the paper smooths the DoA with the IQR rule in a sliding window (Sec. 5.2)
                          los=[(st.pose, sm.smoothed_unit if sm is not None and self.cfg.use_iqr else u,
                                self._sigma_xy(ob.doa.quality)
                                / (math.sqrt(3.0) if sm is not None and self.cfg.use_iqr else 1.0))
                               for st, ob, u, sm in los_obs], c_m_s=self.c, t_h=t_h,
                          use_kalman=self.cfg.use_kalman)
        if motion != "yaw":
            self.yaw.reset()
        if swapped:
            self._resets += 1
        if los_obs:
            self._last_los_t = t_h
        z_alt = self.aids.altitude_at(t_e)
        if np.isfinite(z_alt):
            pf.altitude(z_alt, self.cfg.altitude_sigma_m)
        cov6 = np.zeros((6, 6))
        cov6[:3, :3] = pf.P
        cov6[3:, 3:] = np.eye(3) * 0.5**2
        return self._estimate(t_e, pf.position, pf.velocity, cov6, motion, per, bool(los_obs))

    # ================================================================== output
    def _reported_cov(self, t_e: float, p: np.ndarray, cov: np.ndarray) -> np.ndarray:
        """The covariance to report: the filter's, plus, in the default mode, the errors it
        takes as noise but that are slow biases (a consider covariance; the track itself does
        not change). At a site of several arrays: each array's DoA biases through the
        filter's own gains (:meth:`_with_doa_biases`). At a site of one array, in closed form:

        * The elevation bias left after ``el_bias_table_deg`` (the ceiling's reflection
          depends on where the drone is): ``consider_el_bias_deg`` (by elevation) moves the
          horizontal range r_h = dz / tan(el) by r_h dEl / (sin el cos el), along the
          horizontal line from the array. Where the bias table is ambiguous (a measured
          10.5-13.5 deg is a drone near 8-10 deg biased +3 deg or one near 11-13 deg biased
          ~0), the track's elevation is off by 0.9-1.2 deg rms at 7-13 deg, 0.64 deg at
          15-20 deg, 0.4 deg above.
        * The held height (``consider_height_m``; not with an altitude aid): the hold is a
          pseudo-measurement repeated every window, so P_zz shrinks to centimetres while the
          height stays as wrong as when the hold engaged.
        * The azimuth bias of the reflections (``consider_az_bias_deg``), across the range:
          at 8-10 m the filter's own tangential sigma (a few cm, 20 bearings a second taken
          as independent) was exceeded twice over by a quarter of the errors.

        A route holds the horizontal position across its segment (``route_sigma_m``), so
        there the two DoA biases count only along the current segment.

        On the 52 one-array tuning renders (turn, climb, velocity sweep), errors inside their
        own 95 % ellipsoid 82 -> 92 % (turn 87 -> 98 %, climb 83 -> 89 %, velocity sweep
        68 -> 84 %).
        """
        out = np.array(cov, dtype=float, copy=True)
        if self.mode != "aim":
            return out
        if len(self.arrays) > 1:
            return self._with_doa_biases(out, p)
        cfg = self.cfg
        st = next(iter(self.arrays.values()))
        rel = np.asarray(p, dtype=float) - st.pose.centre_m
        r_h = math.hypot(float(rel[0]), float(rel[1]))
        along = None
        if self._route is not None:
            _, _, ab, ab2 = self._segment_geometry()
            along = ab / math.sqrt(ab2)

        def consider(sigma_m: float, direction: np.ndarray) -> None:
            if along is not None:
                sigma_m, direction = sigma_m * float(direction @ along), along
            out[:3, :3] += sigma_m * sigma_m * np.outer(direction, direction)

        if r_h > 1e-6:
            radial = np.array([rel[0] / r_h, rel[1] / r_h, 0.0])
            if self._el_consider is not None:
                el = math.atan2(abs(float(rel[2])), r_h)
                sigma_deg = _interp_held(math.degrees(el), self._el_consider)
                consider(r_h * math.radians(sigma_deg) / max(math.sin(el) * math.cos(el), 0.05), radial)
            if cfg.consider_az_bias_deg > 0:
                consider(r_h * math.radians(cfg.consider_az_bias_deg), np.array([-radial[1], radial[0], 0.0]))
        if cfg.consider_height_m > 0 and not math.isfinite(self.aids.altitude_at(t_e)):
            out[2, 2] += cfg.consider_height_m**2   # (a route's pull does not hold a height off)
        return out

    def _with_doa_biases(self, out: np.ndarray, p: np.ndarray) -> np.ndarray:
        """``out`` plus ``S B S^T`` of the position: at a site of several arrays, each array's
        slowly varying DoA bias (its reflections: after the bias table, the 1-s median DoA
        error of the warehouse tuning renders is 1.6-2.2 deg of elevation below 15 deg, 0.4
        above, and 0.5-0.8 deg of azimuth below 11 deg, 0.2-0.3 above) moves the track as far
        as that array's bearings decide it, which the filter's own gains say
        (``S = d x / d b``, :meth:`AimFilter.track_biases`): a hover four arrays agree on
        moves little, a leg one array hears along its ray a lot."""
        f = self._filter
        sens = None if f is None else f.bias_sensitivity
        az_tab, el_tab = self._doa_bias_tables
        if sens is None or (az_tab is None and el_tab is None):
            return out
        var = np.zeros(sens.shape[1])
        for st in self.arrays.values():
            d = st.pose.to_array(np.asarray(p, dtype=float) - st.pose.centre_m)
            el = math.degrees(math.atan2(abs(float(d[2])), math.hypot(float(d[0]), float(d[1]))))
            k = self._bias_columns(st)
            for j, tab in enumerate((az_tab, el_tab)):
                if tab is not None:
                    var[k + j] = math.radians(_interp_held(el, tab)) ** 2
        s_p = sens[:3]
        out[:3, :3] += (s_p * var) @ s_p.T
        return out

    def _estimate(self, t_e: float, p: np.ndarray, v: np.ndarray, cov: np.ndarray, motion: Motion, per,
                  used_los: bool) -> Estimate:
        cfg = self.cfg
        t_h = self._t_last if self._t_last is not None else t_e
        status: TrackStatus
        silent_for = (t_h - self._last_heard) if self._last_heard is not None else float("inf")
        los_age = (t_h - self._last_los_t) if self._last_los_t is not None else float("inf")
        sig = math.sqrt(max(float(cov[:3, :3].trace()), 0.0) / 3.0)
        if silent_for > cfg.silence_lost_s or (los_age > cfg.lost_after_s and self._last_los_t is not None):
            status = "lost"
            self._lost = True
        elif los_age <= cfg.tracking_hold_s:
            if self._lost:
                self._lost = False
                self._resets += 1
            status = "tracking"
        elif self._fix_source == "prior" and self._last_los_t is None:
            status = "acquiring"
        else:
            status = "coasting"
        los = any(u is not None and not nlos for st, ob, u, sm, nlos in per)
        quality = min(max(1.0 / (1.0 + sig**2), 0.0), 1.0) * (1.0 if los else 0.6)
        if status == "lost":
            quality = 0.0
        return Estimate(
            t_s=float(t_e),
            position_m=(float(p[0]), float(p[1]), float(p[2])),
            velocity_m_s=(float(v[0]), float(v[1]), float(v[2])),
            covariance=self._reported_cov(t_e, p, cov),
            motion=self.classifier.label(motion),
            los=bool(los),
            quality=quality,
            status=status,
            reset_counter=self._resets,
        )


def _el_table(rows, name: str, *, min_rows: int) -> tuple[list[float], list[float]] | None:
    """A TrackerConfig table of (elevation_deg, value_deg) rows as (knots, values); None when empty."""
    if not rows:
        return None
    try:
        tab = np.asarray(rows, dtype=float)
    except (TypeError, ValueError):     # ragged rows, or not numbers
        tab = np.zeros((0, 0))
    if tab.ndim != 2 or tab.shape[1] != 2 or tab.shape[0] < min_rows or np.any(np.diff(tab[:, 0]) <= 0) \
            or not np.all(np.isfinite(tab)):
        raise TrackingError(f"TrackerConfig.{name}: expected at least {min_rows} (el_deg, value_deg) pairs with "
                            f"increasing el_deg, got {rows!r}")
    return tab[:, 0].tolist(), tab[:, 1].tolist()


def _interp_held(x: float, table: tuple[list[float], list[float]]) -> float:
    """A table (:func:`_el_table`) at x, linearly interpolated, its end values held beyond its knots."""
    xp, fp = table
    return _interp_scalar(min(max(x, xp[0]), xp[-1]), xp, fp)


def _interp_scalar(x: float, xp: list[float], fp: list[float]) -> float:
    """``np.interp(x, xp, fp, left=0.0, right=0.0)`` of one finite x, with numpy's arithmetic
    (``slope * (x - xp[j]) + fp[j]``) but without its array dispatch (run once per DoA)."""
    if x > xp[-1] or x < xp[0]:
        return 0.0
    j = bisect.bisect_right(xp, x) - 1          # xp[j] <= x < xp[j + 1]; the last knot at x == xp[-1]
    if j == len(xp) - 1 or xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    return slope * (x - xp[j]) + fp[j]


def _turn_cos(pts: np.ndarray) -> float:
    """Cosine of the turn at the middle of three route points (1: straight on)."""
    u, w = pts[1] - pts[0], pts[2] - pts[1]
    return float(u @ w) / max(_norm3(u) * _norm3(w), 1e-12)


def _speed_h(f: AimFilter) -> float:
    """The filter's horizontal speed, ``np.hypot(vx, vy)`` (libm's hypot, as before)."""
    vx, vy = f.ekf.x[3:5, 0].tolist()
    return float(np.hypot(vx, vy))


def _norm3(v: np.ndarray) -> float:
    """|v| of a 1-d vector: what np.linalg.norm computes (sqrt of v . v), without its dispatch."""
    return math.sqrt(float(v.dot(v)))


def _inflate(f: AimFilter, factor: float, *, max_pos_m: float = 30.0, max_vel_m_s: float = 6.0) -> None:
    """Widen P[:6, :6] by ``factor``, each diagonal capped (position ``max_pos_m``, velocity
    ``max_vel_m_s`` sigma): repeated inflation must never overflow the covariance."""
    p = f.ekf.P
    p[:6, :6] *= factor
    cap = np.r_[np.full(3, max_pos_m**2), np.full(3, max_vel_m_s**2)]
    d = np.diag(p)[:6]
    over = d > cap
    if over.any():
        s = np.ones(f.n)
        s[:6][over] = np.sqrt(cap[over] / d[over])
        p *= np.outer(s, s)


def _unit_or_none(d: np.ndarray) -> np.ndarray | None:
    """``d`` scaled to unit length, or None when it has (nearly) none."""
    n = math.hypot(*(float(v) for v in d))
    return None if n < 1e-6 else d / n


def _route_normal(route: np.ndarray, p: np.ndarray, seg: int = 0, *, span: int = 2
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Two unit normals of the route segment the drone is on, the foot of the perpendicular,
    and that segment's index.

    The drone follows the route in order: only the current segment ``seg`` and the next one
    are candidates (a closed route meets itself at its start, where "nearest segment" alone
    would pick the last leg), so progress is monotonic.
    """
    seg = int(min(max(seg, 0), route.shape[0] - 2))
    hi = min(seg + span, route.shape[0] - 1)
    a, b = route[seg:hi], route[seg + 1 : hi + 1]
    ab = b - a
    L2 = np.maximum((ab**2).sum(1), 1e-12)
    s = np.clip(((p[None, :] - a) * ab).sum(1) / L2, 0.0, 1.0)
    foot = a + s[:, None] * ab
    k = int(np.argmin(((foot - p[None, :]) ** 2).sum(1)))
    t = ab[k] / math.sqrt(L2[k])
    ref = np.array([0.0, 0.0, 1.0]) if abs(t[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    n1 = np.cross(t, ref)
    n1 /= np.linalg.norm(n1)
    n2 = np.cross(t, n1)
    return n1, n2, foot[k], seg + k


def aids_from_manifest(manifest, *, altitude_source: AltitudeSource | None = None) -> Aids:
    """The aids a recording manifest carries (``takeoff_m``, ``route_m``), plus telemetry altitude."""
    return Aids(takeoff_m=manifest.takeoff_m, route_m=manifest.route_m, altitude_source=altitude_source)


def track_windows(
    arrays: Sequence[ArrayPlacement],
    drone: DroneProfile,
    windows: Iterable[Sequence[Observation]],
    *,
    speed_of_sound_m_s: float,
    mode: Literal["aim", "paper"] = "aim",
    aids: Aids = Aids(),
    config: TrackerConfig = TrackerConfig(),
) -> tuple[list[Estimate], TrackerSummary]:
    """Run a :class:`Tracker` over windows of observations (each window: one observation per
    array, same ``t_s``); returns the estimates (from the first fix on, one per window) and
    the summary. Windows with no observation are skipped."""
    trk = Tracker(arrays, drone, speed_of_sound_m_s=speed_of_sound_m_s, mode=mode, aids=aids, config=config)
    out: list[Estimate] = []
    for obs in windows:
        if not obs:
            continue
        e = trk.update(max(o.t_s for o in obs), obs)
        if e is not None:
            out.append(e)
    return out, trk.summary()
