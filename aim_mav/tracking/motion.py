"""Motion classification per the paper's Table 1, with hysteresis.

|                 | single peak | several peaks |
|-----------------|-------------|---------------|
| unstable DoA    | vertical    | horizontal    |
| stable DoA      | hover       | yaw           |

Peaks: the number of BPF families the front end found (``BpfEstimate.n_peaks``).
DoA stability: judged on the IQR-cleaned DoA over a trailing window
(:class:`~aim_mav.tracking.doa_window.DoaWindowStats`): "unstable" when the DoA trend is
both significant (``chi2_rate`` above a threshold) and physically non-negligible
(``rate_rad_s`` above a floor). With several arrays, the DoA is unstable if any LoS array
sees it move (a motion along one array's line of sight is invisible to that array alone).

Beyond Table 1 (default mode only, ``thrust_hint=True``): the DoA of a drone that has just
started moving has not moved yet, so the first few hundred ms of a climb or a horizontal
leg look "stable". The thrust excess tells them apart: a climb/descent starts with
``|S/S_h - 1|`` of several percent at a single peak, and a horizontal start tilts the drone
(``S/S_h > 1`` with several peaks) while a pure yaw keeps ``S = S_h``. The hint only
overrides "stable" and is off in the paper's mode. The tilt hint reads the median of the
last ``ratio_windows`` ratios: a one-window BPF glitch (S off by tens of %) in the mean
called the in-place yaws of the turn flight horizontal, and the sequence rule then held
that through the whole yaw.

Sequence rule: basic motions follow one another through hover, so a horizontal leg (or a
climb) does not turn into a yaw without a single-peak (braked, hovering) moment in between;
a leg flown along an array's line of sight keeps its DoA nearly still and would otherwise
read as "yaw", and its ZUPT stops the track (a level warehouse leg read "vertical", then
"yaw": the track fell 1.5 m back and stood still while the drone flew on).

Azimuth rule (real renders, ``azimuth_rule=True``): at 1 m/s forward flight the front/back
rotor split is ~1.5 % of the BPF, below what a 50-100 ms window resolves, so a horizontal
leg mostly shows ONE peak family and Table 1 would call it "vertical". A climb or descent
moves only the elevation of every array; a horizontal leg moves the azimuth unless it is
flown along the line of sight. So a significant azimuth trend (``chi2_az``, rate floor)
means horizontal, and a single-peak unstable DoA is vertical only when the azimuth is still
and the thrust says so (or the previous class was not horizontal). The thrust hint then
does not turn a tilted, single-peak horizontal window into "vertical".

Hysteresis: a new class must win ``hold_windows`` consecutive windows before it replaces
the current one (one-window peak merges in a yaw, a stray peak, do not flip the class).

Yaw rule (default mode, ``yaw_split``; the reported label only): an in-place yaw splits
the rotor pairs by 5-10 % for the ~0.4 s its torque takes, then by ~2.5 % while it turns
steadily, which the front end mostly cannot resolve: runs of one family whose S is off by
2-3 % either way, which the thrust hint reads as a climb, and two-family windows 0.3-0.7 %
up, which the tilt hint reads as a horizontal start (the renders' in-place yaws: 27 % of
their LoS windows labelled yaw). Two families split by ``yaw_split`` or more at hover
thrust (within ``tilt_ratio``), at a still azimuth, while the class is not horizontal and
the track still, start a yaw; a balanced split of ``yaw_hold_split`` keeps it for
``yaw_memory_windows``; a moving azimuth ends it (turn flights: 84 %). The filter does NOT act
on it: a leg flown straight along the only array's line of sight from a hover, its rotors
split the same way at the same thrust, would read as a yaw, and a zero-velocity update
would stop its track (synthetic: 7.5 m). :meth:`MotionClassifier.label` gives the class to
report; :meth:`MotionClassifier.update` returns the filter's, as it was without the rule.

Moving-track rule (default mode, ``track_moving``): when no DoA shows motion (none in LoS,
or a still one), Table 1 reads a leg's single BPF family as a climb (the DoA last seen
moving) or a hover, and the filter then flies the tilt's thrust excess as a climb. A track
that keeps moving (its bearings, or a route's dead reckoning) is horizontal flight: the
class is horizontal at once, without hysteresis, while that lasts (warehouse renders: LoS
frames classified right 62-72 -> 70-76 %).
"""

from __future__ import annotations

from dataclasses import dataclass

from aim_mav.records import Motion

__all__ = ["classify_table1", "MotionConfig", "MotionClassifier"]


def classify_table1(n_peaks: int, doa_stable: bool) -> Motion:
    """Table 1: (single | several peaks) x (stable | unstable DoA) -> motion."""
    several = n_peaks >= 2
    if doa_stable:
        return "yaw" if several else "hover"
    return "horizontal" if several else "vertical"


@dataclass(frozen=True)
class MotionConfig:
    window_s: float = 0.8             # trailing window for DoA stability
    chi2_unstable: float = 16.0       # sum of squared slope z-scores over 2 axes
    min_rate_rad_s: float = 0.006     # ~0.35 deg/s: slower than this counts as stable
    nlos_spread_rad: float = 0.06     # in NLoS: stable iff the cleaned DoA spread is below this
    hold_windows: int = 3
    thrust_hint: bool = True
    vertical_ratio: float = 0.008     # |S/S_h - 1| above this at one peak: climbing/descending
    ratio_windows: int = 3            # the hint uses the mean (tilt: median) thrust ratio of this many windows
    tilt_ratio: float = 0.003         # S/S_h - 1 above this at several peaks: tilted (horizontal)
    sequence_rule: bool = True        # horizontal / vertical -> yaw only through hover (the drone brakes first)
    azimuth_rule: bool = True         # a moving azimuth is horizontal flight, whatever the peak count
    smooth_resid_ratio: float = 2.0   # ... and only if the DoA is smooth (not jumping between paths)
    chi2_el_moving: float = 9.0       # elevation trend z^2 (against its own scatter): elevation moves
    chi2_az_moving: float = 8.0       # azimuth trend z^2 above this (and the rate floor): azimuth moves
    yaw_split: float = 0.035          # two families this far apart (of their mean) at hover thrust: a yaw
    yaw_thrust_band: float = 0.008    # |S/S_h - 1| below this keeps a yaw going (to start one: tilt_ratio)
    yaw_hold_split: float = 0.02      # a yaw under way: a (balanced) split this large keeps it going
    yaw_memory_windows: int = 10      # a yaw seen this recently holds through one-peak windows


class MotionClassifier:
    """Table 1 with hysteresis; call :meth:`update` once per window."""

    def __init__(self, config: MotionConfig = MotionConfig()) -> None:
        self.config = config
        self.motion: Motion = "hover"
        self._cand: Motion | None = None
        self._cand_n = 0
        self.raw: Motion = "hover"
        self._ratios: list[float] = []
        self._since_yaw = 10**9         # windows since the last yaw signature
        self._yaw_label = False

    def _yawing(self) -> bool:
        """Whether a yaw's rotor split (at hover thrust) was seen within the memory."""
        return self._since_yaw <= self.config.yaw_memory_windows   # (never, with the rule off)

    def label(self, motion: Motion) -> Motion:
        """The class to report for a window whose filter ran on ``motion``: "yaw" while the
        yaw rule holds (see the module docstring), else ``motion``."""
        return "yaw" if self._yaw_label else motion

    def _note_yaw(self, n_peaks: int, split: float | None, thrust_ratio: float | None,
                  azimuth_moving: bool | None, track_moving: bool) -> None:
        """Yaw rule bookkeeping: a window whose two families split by ``yaw_split`` or more
        at hover thrust (within ``tilt_ratio``) starts a yaw unless the class is horizontal
        or the track moves; a split of ``yaw_hold_split`` within ``yaw_thrust_band`` keeps
        one going; a moving azimuth ends it."""
        c = self.config
        if c.yaw_split <= 0:
            return
        if azimuth_moving:
            self._since_yaw = 10**9
            return
        if self._yawing():
            least, band = c.yaw_hold_split, c.yaw_thrust_band
        elif self.motion != "horizontal" and not track_moving:
            least, band = c.yaw_split, c.tilt_ratio   # no start where the tilt hint sees a tilt
        else:
            least, band = None, 0.0                   # no start from horizontal flight
        signature = (least is not None and n_peaks >= 2 and split is not None and split >= least
                     and thrust_ratio is not None and abs(thrust_ratio - 1.0) < band)
        self._since_yaw = 0 if signature else self._since_yaw + 1

    def decide(self, n_peaks: int, doa_stable: bool | None, thrust_ratio: float | None = None,
               azimuth_moving: bool | None = None, elevation_moving: bool | None = None) -> Motion:
        """The un-smoothed class of one window. ``doa_stable=None`` (no usable DoA) keeps the
        current stability reading implied by the current class. ``azimuth_moving``: whether
        any LoS array sees its azimuth trend (None: unknown)."""
        c = self.config
        if c.azimuth_rule and azimuth_moving is not None:
            if azimuth_moving:
                return "horizontal"
            if elevation_moving and n_peaks < 2 and self.motion != "horizontal":
                return "vertical"      # only the elevation moves: a climb or a descent
            if doa_stable is False and n_peaks < 2 and self.motion == "horizontal":
                # elevation alone moves in a leg flown along the line of sight: stay horizontal
                # unless the thrust says the drone climbs or descends
                if thrust_ratio is None or thrust_ratio != thrust_ratio or abs(thrust_ratio - 1.0) < 3 * c.vertical_ratio:
                    return "horizontal"
                return "vertical"
            if not elevation_moving:
                # neither the azimuth nor (smoothly) the elevation moves: an "unstable" DoA is
                # a DoA jumping between paths (NLoS), not motion; the thrust hint below may
                # still call it vertical
                doa_stable = True
        if doa_stable is None:
            doa_stable = self.motion in ("hover", "yaw")
        if thrust_ratio is not None and thrust_ratio == thrust_ratio:
            self._ratios = (self._ratios + [thrust_ratio])[-c.ratio_windows:]
        else:
            self._ratios = []
        if c.thrust_hint and doa_stable and self._ratios:
            excess = sum(self._ratios) / len(self._ratios) - 1.0
            if n_peaks < 2 and abs(excess) > c.vertical_ratio:
                doa_stable = False
            elif n_peaks >= 2 and sorted(self._ratios)[len(self._ratios) // 2] > 1.0 + c.tilt_ratio:
                doa_stable = False
        return classify_table1(n_peaks, doa_stable)

    def update(self, n_peaks: int, doa_stable: bool | None, thrust_ratio: float | None = None,
               azimuth_moving: bool | None = None, elevation_moving: bool | None = None,
               track_moving: bool = False, split: float | None = None) -> Motion:
        """One window: :meth:`decide`, the sequence rule, hysteresis, and the moving-track
        rule (``track_moving``: the track moves faster than a walking pace; see the module
        docstring). ``raw`` keeps the window's own class."""
        self._note_yaw(n_peaks, split, thrust_ratio, azimuth_moving, track_moving)
        self._yaw_label = self._yawing() and azimuth_moving is False and not elevation_moving
        raw = self.decide(n_peaks, doa_stable, thrust_ratio, azimuth_moving, elevation_moving)
        if self.config.sequence_rule and self.motion in ("horizontal", "vertical") and raw == "yaw":
            raw = self.motion
        self.raw = raw
        if raw == self.motion:
            self._cand, self._cand_n = None, 0
        else:
            if raw == self._cand:
                self._cand_n += 1
            else:
                self._cand, self._cand_n = raw, 1
            if self._cand_n >= self.config.hold_windows:
                self.motion = raw
                self._cand, self._cand_n = None, 0
        if (track_moving and not azimuth_moving and not elevation_moving
                and (self.motion == "vertical" or (elevation_moving is None and self.motion != "horizontal"))):
            self.motion = "horizontal"
        return self.motion
