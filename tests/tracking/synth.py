"""Test-only synthetic observations for the tracker (no audio: what a front end would report).

A truth trajectory is built from basic motions (hover, yaw, horizontal, vertical) with
smooth accelerate/cruise/brake profiles; per 50 ms window and per array this module
computes what an ideal front end plus seeded noise would deliver:

* BPFs from the corrected dynamics (DESIGN.md "Tracker"): total thrust
  T = |m a + drag + m g z_hat| sets S = sum F^2 = S_h T / (m g); in horizontal flight the
  front/back rotor pairs split (a steady aerodynamic split ``split_f2`` of F^2 plus a
  share proportional to |a_h|); in yaw the pairs split per eq. 1,
  sum_A F^2 - sum_B F^2 = I beta / (k_Q / n^2). Peaks closer than ``merge_hz`` merge.
  Noise ``bpf_sigma_hz`` per peak; the true hover BPF may differ from the profile's
  (``hover_bpf_bias_hz``) so that online calibration matters.
* DoAs from geometry at the *emission* time t_e solving t_h = t_e + |p(t_e) - c| / c,
  with planar-array noise: isotropic ``doa_sigma_xy`` on u_xy (so elevation is poor near
  the array plane), occasional outliers, and NLoS intervals where the DoA is biased by a
  slowly wandering offset and erratic, with lower quality and level.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from aim_mav.config import ArrayGeometry, ArrayPlacement, DroneProfile, load_drone, load_geometry, speed_of_sound_m_s
from aim_mav.records import BpfEstimate, DoaEstimate, Observation

G = 9.80665
WINDOW_S = 0.05


@dataclass(frozen=True)
class Seg:
    """One basic motion. horizontal: ``move_m`` (dx, dy) in the site frame; vertical: ``dz_m``;
    yaw: ``dpsi_deg``; hover: nothing. ``duration_s`` total, ``ramp_s`` accel/brake time."""

    motion: str
    duration_s: float
    move_m: tuple[float, float] = (0.0, 0.0)
    dz_m: float = 0.0
    dpsi_deg: float = 0.0
    ramp_s: float = 1.0
    turn_deg: float = 0.0     # horizontal: the path direction turns by this much along the leg (an arc)


@dataclass
class Truth:
    t_s: np.ndarray
    pos_m: np.ndarray
    vel_m_s: np.ndarray
    acc_m_s2: np.ndarray
    yaw_rad: np.ndarray
    yaw_acc_rad_s2: np.ndarray
    motion: np.ndarray   # str labels

    def at(self, t: float | np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return np.stack([np.interp(t, self.t_s, self.pos_m[:, k]) for k in range(3)], axis=-1)

    def vel_at(self, t: float | np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)
        return np.stack([np.interp(t, self.t_s, self.vel_m_s[:, k]) for k in range(3)], axis=-1)

    def motion_at(self, t: float) -> str:
        i = int(np.clip(np.searchsorted(self.t_s, t), 0, self.t_s.size - 1))
        return str(self.motion[i])


def _profile(tau: np.ndarray, total: float, dist: float, ramp: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Trapezoidal speed profile covering ``dist`` in ``total`` s with ``ramp`` s ramps."""
    ramp = min(ramp, total / 2)
    vc = dist / (total - ramp)
    a = vc / ramp
    s = np.where(tau < ramp, 0.5 * a * tau**2,
                 np.where(tau < total - ramp, 0.5 * a * ramp**2 + vc * (tau - ramp),
                          dist - 0.5 * a * (total - tau) ** 2))
    v = np.where(tau < ramp, a * tau, np.where(tau < total - ramp, vc, a * (total - tau)))
    acc = np.where(tau < ramp, a, np.where(tau < total - ramp, 0.0, -a))
    return s, v, acc


def build_truth(start_m: tuple[float, float, float], segs: list[Seg], *, yaw0_deg: float = 0.0, dt: float = 0.005) -> Truth:
    ts, ps, vs, accs, yaws, yaccs, mots = [], [], [], [], [], [], []
    p = np.array(start_m, dtype=float)
    yaw = np.radians(yaw0_deg)
    t0 = 0.0
    for sg in segs:
        n = max(1, int(round(sg.duration_s / dt)))
        tau = np.arange(n) * dt
        pos = np.repeat(p[None, :], n, 0)
        vel = np.zeros((n, 3))
        acc = np.zeros((n, 3))
        yw = np.full(n, yaw)
        ya = np.zeros(n)
        if sg.motion == "horizontal" and sg.turn_deg != 0.0:
            # an arc: path length L = |move_m| (+ climb), the direction turns linearly with s
            L = float(np.hypot(*sg.move_m))
            s, v, a = _profile(tau, sg.duration_s, L, sg.ramp_s)
            th0 = np.arctan2(sg.move_m[1], sg.move_m[0])
            k = np.radians(sg.turn_deg) / L
            th = th0 + k * s
            dirs = np.stack([np.cos(th), np.sin(th), np.zeros_like(th)], 1)
            ds = np.diff(np.r_[0.0, s])
            pos = p + np.cumsum(dirs * ds[:, None], 0)
            pos[:, 2] += sg.dz_m * s / L
            vz = v * sg.dz_m / L
            vel = v[:, None] * dirs
            vel[:, 2] = vz
            nrm = np.stack([-np.sin(th), np.cos(th), np.zeros_like(th)], 1)
            acc = a[:, None] * dirs + (k * v**2)[:, None] * nrm
            acc[:, 2] = a * sg.dz_m / L
            p = pos[-1] + dirs[-1] * (L - s[-1]) if s[-1] < L else pos[-1]
            p = p.copy()
        elif sg.motion == "horizontal":
            d = np.array([sg.move_m[0], sg.move_m[1], sg.dz_m])
            L = float(np.linalg.norm(d))
            s, v, a = _profile(tau, sg.duration_s, L, sg.ramp_s)
            e = d / L
            pos = p + s[:, None] * e
            vel = v[:, None] * e
            acc = a[:, None] * e
            p = p + d
        elif sg.motion == "vertical":
            L = abs(sg.dz_m)
            s, v, a = _profile(tau, sg.duration_s, L, sg.ramp_s)
            e = np.array([0.0, 0.0, np.sign(sg.dz_m)])
            pos = p + s[:, None] * e
            vel = v[:, None] * e
            acc = a[:, None] * e
            p = p + e * L
        elif sg.motion == "yaw":
            dpsi = np.radians(sg.dpsi_deg)
            T = sg.duration_s
            beta = 4 * dpsi / T**2
            ya = np.where(tau < T / 2, beta, -beta)
            ang = np.where(tau < T / 2, 0.5 * beta * tau**2, dpsi - 0.5 * beta * (T - tau) ** 2)
            yw = yaw + ang
            yaw = yaw + dpsi
        ts.append(t0 + tau)
        ps.append(pos)
        vs.append(vel)
        accs.append(acc)
        yaws.append(yw)
        yaccs.append(ya)
        mots.append(np.full(n, sg.motion, dtype=object))
        t0 += n * dt
    return Truth(np.concatenate(ts), np.concatenate(ps), np.concatenate(vs), np.concatenate(accs),
                 np.concatenate(yaws), np.concatenate(yaccs), np.concatenate(mots))


@dataclass
class SynthConfig:
    bpf_sigma_hz: float = 0.3
    hover_bpf_bias_hz: float = 4.0        # true hover BPF - profile hover BPF
    split_f2: float = 0.04                # steady front/back split of F^2 in horizontal flight
    merge_hz: float = 3.0
    p_peak_miss: float = 0.02
    doa_sigma_xy: float = 0.013           # ~0.75 deg
    p_outlier: float = 0.02
    nlos_bias_rad: float = 0.12           # rms of the wandering NLoS offset (~7 deg)
    nlos_bias_tau_s: float = 1.0          # its correlation time
    nlos_sigma_xy: float = 0.07           # erratic NLoS jitter (~4 deg)
    nlos_p_outlier: float = 0.1
    nlos_level_drop_db: float = 12.0
    silent: list[tuple[float, float]] = field(default_factory=list)
    temperature_c: float = 20.0


@dataclass
class SynthRun:
    arrays: list[ArrayPlacement]
    drone: DroneProfile
    truth: Truth
    windows: list[list[Observation]]
    t_hear_s: np.ndarray
    los: np.ndarray            # [n_windows, n_arrays] bool, truth LoS per array
    t_emit_s: np.ndarray       # [n_windows, n_arrays] true emission time of what each array heard
    c_m_s: float


def placement(aid: str, pos: tuple[float, float, float], *, yaw_deg: float = 0.0, geometry: str = "respeaker_6mic") -> ArrayPlacement:
    g: ArrayGeometry = load_geometry(geometry)
    return ArrayPlacement(id=aid, geometry=g, position_m=pos, yaw_deg=yaw_deg)


def _bpfs(truth: Truth, i: int, drone: DroneProfile, f_hover: float) -> list[float]:
    n = drone.n_rotors
    s_h = n * f_hover**2
    m = drone.mass_kg
    v = truth.vel_m_s[i]
    a = truth.acc_m_s2[i]
    mot = truth.motion[i]
    drag = np.array([drone.drag_h_n_s2_m2 * v[0] * np.hypot(v[0], v[1]),
                     drone.drag_h_n_s2_m2 * v[1] * np.hypot(v[0], v[1]),
                     drone.drag_v_n_s2_m2 * v[2] * abs(v[2])])
    thrust = m * a + drag + np.array([0.0, 0.0, m * G])
    s = s_h * float(np.linalg.norm(thrust)) / (m * G)
    if mot == "horizontal":
        ah = float(np.hypot(a[0], a[1]))
        delta = 0.04 + 0.02 * ah / G
        f_lo = np.sqrt(s / n * (1 - delta))
        f_hi = np.sqrt(s / n * (1 + delta))
        return [f_lo, f_hi]
    if mot == "yaw":
        kq = drone.torque_to_thrust_m * (m * G / s_h)
        diff = drone.inertia_zz_kg_m2 * abs(truth.yaw_acc_rad_s2[i]) / kq
        f_a = np.sqrt((s + diff) / n)
        f_b = np.sqrt(max(s - diff, 1.0) / n)
        return [f_b, f_a]
    return [np.sqrt(s / n)]


def synthesize(
    truth: Truth,
    arrays: list[ArrayPlacement],
    rng: np.random.Generator,
    *,
    drone: DroneProfile | None = None,
    nlos: dict[str, list[tuple[float, float]]] | None = None,
    cfg: SynthConfig = SynthConfig(),
) -> SynthRun:
    drone = drone or load_drone("dji_mini2")
    c = speed_of_sound_m_s(cfg.temperature_c)
    nlos = nlos or {}
    f_hover = drone.hover_bpf_hz + cfg.hover_bpf_bias_hz
    t_end = truth.t_s[-1]
    t_hear = np.arange(WINDOW_S / 2, t_end + 0.03, WINDOW_S)
    centres = [np.asarray(a.position_m, float) for a in arrays]
    rots = [a.rotation for a in arrays]
    n_w, n_a = t_hear.size, len(arrays)
    los = np.ones((n_w, n_a), bool)
    t_emit = np.zeros((n_w, n_a))
    bias = rng.normal(0.0, cfg.nlos_bias_rad, (n_a, 2))
    windows: list[list[Observation]] = []
    rho = np.exp(-WINDOW_S / cfg.nlos_bias_tau_s)
    for w, th in enumerate(t_hear):
        obs = []
        silent = any(a <= th < b for a, b in cfg.silent)
        bias = rho * bias + np.sqrt(1 - rho**2) * rng.normal(0.0, cfg.nlos_bias_rad, (n_a, 2))
        for k, arr in enumerate(arrays):
            te = th
            for _ in range(4):
                te = th - float(np.linalg.norm(truth.at(max(te, 0.0)) - centres[k])) / c
            te = max(te, 0.0)
            t_emit[w, k] = te
            p = truth.at(te)
            r = float(np.linalg.norm(p - centres[k]))
            if silent:
                obs.append(Observation(t_s=float(th), array_id=arr.id, bpf=None, doa=None,
                                       level_db=float("nan"), snr_db=float("nan"), flags=frozenset({"silent"})))
                continue
            i = int(np.clip(np.searchsorted(truth.t_s, te), 0, truth.t_s.size - 1))
            is_nlos = any(a <= te < b for a, b in nlos.get(arr.id, []))
            los[w, k] = not is_nlos
            # --- BPF
            f = sorted(_bpfs(truth, i, drone, f_hover))
            f = [x + rng.normal(0.0, cfg.bpf_sigma_hz) for x in f]
            if len(f) == 2 and (abs(f[1] - f[0]) < cfg.merge_hz or rng.random() < cfg.p_peak_miss):
                f = [0.5 * (f[0] + f[1])]
            bpf = BpfEstimate(bpf_hz=float(np.mean(f)), peaks_hz=tuple(float(x) for x in f),
                              peak_levels_db=tuple(60.0 for _ in f), quality=0.9)
            # --- DoA (array frame)
            u = rots[k].T @ (p - centres[k]) / r
            if is_nlos:
                az = np.arctan2(u[1], u[0]) + bias[k, 0]
                el = np.arcsin(np.clip(u[2], -1, 1)) + 0.5 * bias[k, 1]
                u = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
                sig, p_out, q = cfg.nlos_sigma_xy, cfg.nlos_p_outlier, rng.uniform(0.2, 0.5)
                level = drone.spl_1m_db - 20 * np.log10(max(r, 0.1)) - cfg.nlos_level_drop_db
            else:
                sig, p_out, q = cfg.doa_sigma_xy, cfg.p_outlier, rng.uniform(0.75, 0.95)
                level = drone.spl_1m_db - 20 * np.log10(max(r, 0.1))
            if rng.random() < p_out:
                az = rng.uniform(-np.pi, np.pi)
                el = rng.uniform(0.0, np.radians(60))
                q *= 0.5
            else:
                uxy = u[:2] + rng.normal(0.0, sig, 2)
                nxy = np.linalg.norm(uxy)
                if nxy > 1.0:          # a planar array cannot report below its plane: el = 0
                    uxy /= nxy
                    nxy = 1.0
                az = float(np.arctan2(uxy[1], uxy[0]))
                el = float(np.arccos(nxy))
            doa = DoaEstimate(azimuth_rad=float(az), elevation_rad=float(el), quality=float(q),
                              sharpness=8.0 if not is_nlos else 3.0, residual_s=1e-6)
            obs.append(Observation(t_s=float(th), array_id=arr.id, bpf=bpf, doa=doa,
                                   level_db=float(level + rng.normal(0, 1.0)), snr_db=20.0))
        windows.append(obs)
    return SynthRun(arrays, drone, truth, windows, t_hear, los, t_emit, c)


def square_flight(side_m: float = 10.0, *, start=(1.0, 1.0, 0.3), height_m: float = 1.5, leg_s: float = 7.0,
                  yaw_at_corners: bool = True, hover_s: float = 1.5, climb_s: float = 3.0,
                  descend: bool = True) -> Truth:
    """Take off (climb), hover, then a square of ``side_m``: at each corner hover, yaw 90 deg,
    hover, fly the next leg forward; finally (``descend``) descend."""
    segs = [Seg("hover", 1.0), Seg("vertical", climb_s, dz_m=height_m - start[2], ramp_s=1.0), Seg("hover", hover_s)]
    dirs = [(side_m, 0.0), (0.0, side_m), (-side_m, 0.0), (0.0, -side_m)]
    for j, d in enumerate(dirs):
        if yaw_at_corners and j > 0:
            segs += [Seg("yaw", 2.0, dpsi_deg=90.0), Seg("hover", 1.0)]
        segs += [Seg("horizontal", leg_s, move_m=d, ramp_s=1.2), Seg("hover", hover_s)]
    if descend:
        segs += [Seg("vertical", climb_s, dz_m=-(height_m - start[2]) * 0.6, ramp_s=1.0), Seg("hover", 1.0)]
    return build_truth(start, segs)


def climbing_turning_flight(*, start=(2.0, 2.0, 0.3)) -> Truth:
    """Flights Table 1 does not cover: a leg that climbs while moving, an arc (turn while
    moving), a leg that descends while moving, then back."""
    segs = [
        Seg("hover", 1.0), Seg("vertical", 3.0, dz_m=1.0, ramp_s=1.0), Seg("hover", 1.5),
        Seg("horizontal", 7.0, move_m=(7.0, 0.0), dz_m=1.0, ramp_s=1.2), Seg("hover", 1.5),
        Seg("horizontal", 9.0, move_m=(0.0, 7.0), turn_deg=90.0, ramp_s=1.2), Seg("hover", 1.5),
        Seg("horizontal", 7.0, move_m=(-6.0, 0.0), dz_m=-0.8, ramp_s=1.2), Seg("hover", 1.5),
        Seg("yaw", 2.0, dpsi_deg=-90.0), Seg("hover", 1.0),
        Seg("horizontal", 6.0, move_m=(0.0, -5.0), ramp_s=1.2), Seg("hover", 1.5),
    ]
    return build_truth(start, segs)


def one_array_run(truth: Truth, seed: int, position_m=(7.0, -1.0, 0.05)) -> tuple[SynthRun, np.random.Generator]:
    """``truth`` heard by one 6-mic array ("a1"), LoS throughout; the generator goes on from
    where the synthesis left it, for the test's own changes to the observations."""
    rng = np.random.default_rng(seed)
    return synthesize(truth, [placement("a1", position_m)], rng), rng


def emission_point(run: SynthRun, w: int, k: int = 0) -> np.ndarray:
    """Where the drone was when the sound array ``k`` heard in window ``w`` left it."""
    return run.truth.at(run.t_emit_s[w, k])


def track_errors(run: SynthRun, aids, *, after_s: float, **config):
    """(tracker, 3-D errors of its estimates after ``after_s``) for ``run`` tracked with
    ``aids`` and TrackerConfig(**config), the elevation-bias table off (the synthesized DoAs
    have none)."""
    from aim_mav.tracking import Tracker, TrackerConfig

    trk = Tracker(run.arrays, run.drone, speed_of_sound_m_s=run.c_m_s, aids=aids,
                  config=TrackerConfig(el_bias_table_deg=(), **config))
    err = []
    for obs in run.windows:
        e = trk.update(obs[0].t_s, obs)
        if e is not None and e.t_s > after_s:
            err.append(np.linalg.norm(np.array(e.position_m) - run.truth.at(e.t_s)))
    return trk, np.array(err)
