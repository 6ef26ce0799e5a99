"""Propagation from a moving point source to microphones: paths, delays, gains, bands.

Paths: the direct path and, in a box room, the six first-order image sources (floor,
ceiling, west, east, south, north; Allen & Berkley 1979), each scaled by its surface's
pressure reflection coefficient (surfaces with coefficient 0 are skipped).

Per path and microphone, at a control grid of reception times t (every ``hop`` samples),
the emission time solves ``tau = |x_img(t - tau) - mic| / c`` (three fixed-point
iterations; a moving source's Doppler shift follows from the time-varying delay). The
received pressure is

    p_mic(t) = sum_paths  (rho_p / L_p(t)) * [sum_b g_pb(t_e) s_b](t - tau_p(t))

with ``s_b`` the source split into octave bands (complementary raised-cosine masks in
frequency, so the bands sum back to the source), ``L_p`` the path length, ``rho_p`` the
reflection coefficient and ``g_pb = 10^(-(alpha_b L_p + A_pb)/20)`` holding air absorption
(ISO 9613-1 at 20 C, 50 % RH, tabulated) and diffraction loss. The delayed read is a
4-point (cubic) Lagrange fractional delay; delay and gain are linear between control
points.

Obstacles (axis-aligned boxes): each leg of a path (source->mic, or source->reflection
point and reflection point->mic) is tested against every box. A blocked leg is replaced by
the shortest way around the box, either around its vertical edges (2-D shortest path in
plan view, then unfolded in height) or over its top (2-D shortest path in the vertical
plane through the leg; under the box only if it does not stand on the floor). The detour
``delta`` gives Maekawa's (1968) barrier attenuation ``A = 10 log10(3 + 20 N)`` dB,
``N = 2 delta / lambda`` (frequency dependent, capped at 25 dB per box), and the diffracted
wave arrives from the last diffracting edge point V: per microphone its length is
``L_detour - |V - centre| + |V - mic|``. As the drone moves the winning edge moves or jumps
(top vs side), which is what makes the DoA wander behind a shelf (paper Fig. 10).
Geometry of obstacles is evaluated once per array at the array centre.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import scipy.fft as sfft

from aim_mav.config import Box, Room

__all__ = [
    "OCTAVE_CENTRES_HZ",
    "AIR_ABSORPTION_DB_M",
    "maekawa_db",
    "split_bands",
    "image_transforms",
    "leg_detour",
    "propagate",
    "Trajectory",
]

OCTAVE_CENTRES_HZ = np.array([250.0, 500.0, 1000.0, 2000.0, 4000.0, 8000.0, 16000.0])
# ISO 9613-1 pure-tone absorption at 20 C, 50 % relative humidity, dB per metre.
AIR_ABSORPTION_DB_M = np.array([0.0011, 0.0019, 0.0037, 0.0097, 0.0328, 0.117, 0.39])
MAEKAWA_CAP_DB = 25.0
_EPS = 1e-6


@dataclass(frozen=True, eq=False)
class Trajectory:
    """Source positions ``position_m`` [shape=(n, 3)] at times ``t_s`` [shape=(n,)] (held at the ends)."""

    t_s: np.ndarray
    position_m: np.ndarray

    @staticmethod
    def static(position_m: Sequence[float]) -> Trajectory:
        p = np.asarray(position_m, float)
        return Trajectory(np.array([0.0, 1.0]), np.stack([p, p]))

    def at(self, t_s: np.ndarray) -> np.ndarray:
        t = np.asarray(t_s, float)
        return np.stack([np.interp(t, self.t_s, self.position_m[:, k]) for k in range(3)], axis=-1)


def maekawa_db(delta_m: np.ndarray, frequency_hz: float | np.ndarray, speed_of_sound_m_s: float) -> np.ndarray:
    """Barrier attenuation ``10 log10(3 + 20 N)``, ``N = 2 delta f / c``; 0 where delta <= 0 (not blocked)."""
    delta = np.asarray(delta_m, float)
    n = 2.0 * np.maximum(delta, 0.0) * np.asarray(frequency_hz) / speed_of_sound_m_s
    a = np.minimum(10.0 * np.log10(3.0 + 20.0 * n), MAEKAWA_CAP_DB)
    return np.where(delta > 0, a, 0.0)


def split_bands(x: np.ndarray, sample_rate_hz: int, *, centres_hz: np.ndarray = OCTAVE_CENTRES_HZ) -> np.ndarray:
    """Octave bands [shape=(n_bands, n)] of ``x`` whose sum is ``x`` (raised-cosine crossovers)."""
    n = x.shape[-1]
    n_fft = sfft.next_fast_len(n, real=True)
    spec = sfft.rfft(np.asarray(x, np.float32), n_fft)  # single precision: ample for audio, 2x faster
    f = np.fft.rfftfreq(n_fft, 1.0 / sample_rate_hz)
    edges = np.sqrt(centres_hz[:-1] * centres_hz[1:])
    lf = np.log2(np.maximum(f, 1.0))
    rises = [0.5 - 0.5 * np.cos(math.pi * np.clip((lf - math.log2(e)) / 0.5 + 0.5, 0.0, 1.0)) for e in edges]
    masks = [1.0 - rises[0]] + [rises[k] - rises[k + 1] for k in range(len(rises) - 1)]
    out = np.empty((len(centres_hz), n), np.float32)
    for b, m in enumerate(masks):
        out[b] = sfft.irfft(spec * m.astype(np.float32), n_fft)[:n]
    out[-1] = x - out[:-1].sum(axis=0)  # the top band is the rest: the bands sum to x exactly
    return out


def image_transforms(room: Room | None, *, reflections: bool) -> list[tuple[str, np.ndarray, np.ndarray, float, int, float]]:
    """Paths as (name, sign[3], offset[3], reflection coefficient, axis, plane coordinate).

    ``image = sign * x + offset``; the direct path has sign 1, offset 0, axis -1.
    """
    out = [("direct", np.ones(3), np.zeros(3), 1.0, -1, 0.0)]
    if room is None or not reflections:
        return out
    lo, hi = room.min_m, room.max_m
    for name, axis, plane in (("west", 0, lo[0]), ("east", 0, hi[0]), ("south", 1, lo[1]), ("north", 1, hi[1]),
                              ("floor", 2, lo[2]), ("ceiling", 2, hi[2])):
        rho = float(room.reflection.get(name, 0.0))
        if rho <= 0.0:
            continue
        sign = np.ones(3)
        sign[axis] = -1.0
        off = np.zeros(3)
        off[axis] = 2.0 * plane
        out.append((name, sign, off, rho, axis, plane))
    return out


# ------------------------------------------------------------------------------------
# Shortest way around a box
# ------------------------------------------------------------------------------------


def _seg_hits_rect(p: np.ndarray, q: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """True where segment p->q [shape=(n, 2)] passes through the open rectangle [lo, hi]."""
    t0 = np.zeros(p.shape[0])
    t1 = np.ones(p.shape[0])
    inside = np.ones(p.shape[0], bool)
    for k in range(p.shape[1]):
        d = q[:, k] - p[:, k]
        a = lo[..., k] + _EPS
        b = hi[..., k] - _EPS
        par = np.abs(d) < 1e-12
        inside &= ~par | ((p[:, k] > a) & (p[:, k] < b))
        with np.errstate(divide="ignore", invalid="ignore"):
            ta = (a - p[:, k]) / d
            tb = (b - p[:, k]) / d
        lo_t = np.where(par, -np.inf, np.minimum(ta, tb))
        hi_t = np.where(par, np.inf, np.maximum(ta, tb))
        t0 = np.maximum(t0, lo_t)
        t1 = np.minimum(t1, hi_t)
    return inside & (t0 < t1)


def _detour_2d(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Shortest path a->b [shape=(n, 2)] around rectangle [lo, hi] (per row or shared).

    Enumerates chains through 1, 2 or 3 consecutive corners, keeps those whose legs stay
    outside the rectangle; returns (length [n], last corner before b [n, 2]); rows with no
    valid chain get length inf.
    """
    n = a.shape[0]
    lo = np.broadcast_to(lo, (n, 2))
    hi = np.broadcast_to(hi, (n, 2))
    corners = np.stack([np.stack([lo[:, 0], lo[:, 1]], -1), np.stack([hi[:, 0], lo[:, 1]], -1),
                        np.stack([hi[:, 0], hi[:, 1]], -1), np.stack([lo[:, 0], hi[:, 1]], -1)], axis=1)  # (n, 4, 2)
    best = np.full(n, np.inf)
    last = np.full((n, 2), np.nan)
    chains = [[i] for i in range(4)]
    chains += [[i, (i + s) % 4] for i in range(4) for s in (1, 3)]
    chains += [[i, (i + s) % 4, (i + 2 * s) % 4] for i in range(4) for s in (1, 3)]
    for ch in chains:
        pts = [a] + [corners[:, c] for c in ch] + [b]
        length = np.zeros(n)
        ok = np.ones(n, bool)
        for u, v in zip(pts[:-1], pts[1:]):
            length += np.linalg.norm(v - u, axis=-1)
            ok &= ~_seg_hits_rect(u, v, lo, hi)
        better = ok & (length < best)
        best = np.where(better, length, best)
        last = np.where(better[:, None], corners[:, ch[-1]], last)
    return best, last


def leg_detour(p: np.ndarray, q: np.ndarray, box: Box, *, floor_z_m: float | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For legs p->q [shape=(n, 3)]: (blocked [n] bool, detour length [n], last edge point V [n, 3]).

    Where not blocked the length is |q - p| and V is NaN.
    """
    lo = np.asarray(box.min_m, float)
    hi = np.asarray(box.max_m, float)
    direct = np.linalg.norm(q - p, axis=-1)
    blocked = _seg_hits_rect(p, q, lo, hi)
    length = direct.copy()
    v_out = np.full(p.shape, np.nan)
    if not blocked.any():
        return blocked, length, v_out
    pb, qb = p[blocked], q[blocked]
    # (a) around the vertical edges: plan view, then unfolded in height
    l2, v2 = _detour_2d(pb[:, :2], qb[:, :2], lo[:2], hi[:2])
    dz = qb[:, 2] - pb[:, 2]
    la = np.sqrt(l2**2 + dz**2)
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = np.clip((l2 - np.linalg.norm(qb[:, :2] - v2, axis=-1)) / l2, 0.0, 1.0)
    va = np.concatenate([v2, (pb[:, 2] + frac * dz)[:, None]], axis=-1)
    # (b) over (or under) the box in the vertical plane through the leg
    dh = qb[:, :2] - pb[:, :2]
    lh = np.linalg.norm(dh, axis=-1)
    u = dh / np.maximum(lh, 1e-12)[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        s_lo = np.full(lh.shape, -np.inf)
        s_hi = np.full(lh.shape, np.inf)
        for k in range(2):
            ta = (lo[k] - pb[:, k]) / u[:, k]
            tb = (hi[k] - pb[:, k]) / u[:, k]
            par = np.abs(u[:, k]) < 1e-12
            s_lo = np.maximum(s_lo, np.where(par, -np.inf, np.minimum(ta, tb)))
            s_hi = np.minimum(s_hi, np.where(par, np.inf, np.maximum(ta, tb)))
    z_lo = lo[2] - (1e3 if floor_z_m is not None and lo[2] <= floor_z_m + 0.01 else 0.0)
    rlo = np.stack([s_lo, np.full(lh.shape, z_lo)], -1)
    rhi = np.stack([s_hi, np.full(lh.shape, hi[2])], -1)
    good = (lh > 1e-9) & np.isfinite(s_lo) & np.isfinite(s_hi)
    lb = np.full(lh.shape, np.inf)
    vb = np.full((lh.size, 3), np.nan)
    if good.any():
        a2 = np.stack([np.zeros(good.sum()), pb[good, 2]], -1)
        b2 = np.stack([lh[good], qb[good, 2]], -1)
        lg, vg = _detour_2d(a2, b2, rlo[good], rhi[good])
        lb[good] = lg
        vb[good] = np.concatenate([pb[good, :2] + vg[:, :1] * u[good], vg[:, 1:]], axis=-1)
    use_b = lb < la
    lbest = np.where(use_b, lb, la)
    vbest = np.where(use_b[:, None], vb, va)
    fail = ~np.isfinite(lbest)
    lbest = np.where(fail, direct[blocked], lbest)
    length[blocked] = lbest
    v_out[blocked] = np.where(fail[:, None], np.nan, vbest)
    return blocked, length, v_out


# ------------------------------------------------------------------------------------
# Rendering
# ------------------------------------------------------------------------------------


def _lagrange_read(xp: np.ndarray, pos: np.ndarray) -> np.ndarray:
    """Cubic (4-point) Lagrange interpolation of padded signal ``xp`` at positions ``pos``.

    Farrow form: with x_-1..x_2 around floor(pos) and d the fraction,
    y = x_0 + d (c1 + d (c2 + d c3)), c2 = (x_-1 + x_1)/2 - x_0,
    c3 = (x_2 - x_-1)/6 + (x_0 - x_1)/2, c1 = x_1 - x_0 - c2 - c3.
    """
    i = np.clip(pos.astype(np.int64), 1, xp.size - 3)
    d = (pos - i).astype(xp.dtype)
    xm1, x0, x1, x2 = xp[i - 1], xp[i], xp[i + 1], xp[i + 2]
    c2 = 0.5 * (xm1 + x1) - x0
    c3 = (x2 - xm1) * np.float32(1.0 / 6.0) + 0.5 * (x0 - x1)
    c1 = x1 - x0 - c2 - c3
    return ((c3 * d + c2) * d + c1) * d + x0


def _lin_up(vc: np.ndarray, k0: int, n_blk: int, hop: int, fr: np.ndarray) -> np.ndarray:
    v = vc[k0: k0 + n_blk + 1]
    return (v[:-1, None] + (v[1:] - v[:-1])[:, None] * fr[None, :]).ravel()


def _obstacle_terms(legs, img, centre, obstacles, centres, c, floor_z, dec):
    """Detour, per-band attenuation, last edge point and length to it, on the control grid.

    Obstacle geometry changes slowly, so it is evaluated every ``dec`` control points and
    interpolated linearly (an on/off transition becomes a ramp of ``dec`` control steps;
    at the shadow boundary the detour is zero, so delays stay continuous).
    """
    n_c = img.shape[0]
    delta = np.zeros(n_c)
    atten = np.zeros((len(centres), n_c))
    vertex = np.full((n_c, 3), np.nan)
    lead = np.zeros(n_c)
    if not obstacles:
        return delta, atten, vertex, lead
    k = np.unique(np.r_[np.arange(0, n_c, dec), n_c - 1])
    d_c = np.zeros(k.size)
    a_c = np.zeros((len(centres), k.size))
    v_c = np.full((k.size, 3), np.nan)
    for li, (p, q) in enumerate(legs):
        pk, qk = np.asarray(p)[k], np.asarray(q)[k]
        for box in obstacles:
            blocked, length, v = leg_detour(pk, qk, box, floor_z_m=floor_z)
            if not blocked.any():
                continue
            d = length - np.linalg.norm(qk - pk, axis=-1)
            d_c += d
            a_c += maekawa_db(d[None, :], centres[:, None], c)
            if li == len(legs) - 1:
                has_v = blocked & np.all(np.isfinite(v), axis=-1)
                v_c = np.where(has_v[:, None], v, v_c)
    idx = np.arange(n_c)
    delta = np.interp(idx, k, d_c)
    atten = np.stack([np.interp(idx, k, a) for a in a_c])
    has_c = np.all(np.isfinite(v_c), axis=-1)
    if has_c.any():
        near = np.interp(idx, k, has_c.astype(float)) > 0.0
        kv = k[has_c]
        vertex = np.stack([np.interp(idx, kv, v_c[has_c, j]) for j in range(3)], axis=-1)
        vertex[~near] = np.nan
        l_centre = np.linalg.norm(img - centre, axis=-1) + delta
        lead = l_centre - np.where(near, np.linalg.norm(np.nan_to_num(vertex) - centre, axis=-1), 0.0)
    return delta, atten, vertex, lead


def propagate(
    source_pa_1m: np.ndarray,
    trajectory: Trajectory,
    mic_groups: Sequence[np.ndarray],
    *,
    sample_rate_hz: int,
    n_samples: int,
    speed_of_sound_m_s: float,
    source_t0_s: float = 0.0,
    out_t0_s: float = 0.0,
    room: Room | None = None,
    obstacles: Sequence[Box] = (),
    reflections: bool = True,
    air_absorption: bool = True,
    hop: int = 64,
    progress: Callable[[float], None] | None = None,
) -> list[np.ndarray]:
    """Render a (moving) point source at every microphone of every group.

    ``source_pa_1m`` [shape=(n_src,)]: pressure at 1 m, sample k emitted at
    ``source_t0_s + k / fs``; ``mic_groups``: per array the microphone positions in the
    site frame [shape=(n_mics, 3)]. Returns per group [shape=(n_mics, n_samples)], sample j
    received at ``out_t0_s + j / fs`` (float32). ``progress(fraction)`` is called as work proceeds.
    """
    fs = float(sample_rate_hz)
    c = speed_of_sound_m_s
    n_blocks = -(-n_samples // hop)
    n_c = n_blocks + 1
    t_r = out_t0_s + np.arange(n_c) * hop / fs
    paths = image_transforms(room, reflections=reflections)
    need_bands = air_absorption or bool(obstacles)
    bands = split_bands(source_pa_1m, sample_rate_hz) if need_bands else source_pa_1m[None]
    centres = OCTAVE_CENTRES_HZ if need_bands else np.array([1000.0])
    alpha = AIR_ABSORPTION_DB_M if air_absorption else np.zeros(len(centres))
    pad_lo, pad_hi = 4, 8
    floor_z = room.min_m[2] if room is not None else None
    chunk_blocks = max(1, 65536 // hop)
    fr = np.arange(hop) / hop
    fr32 = fr.astype(np.float32)
    dec = max(1, int(round(fs / hop / 50.0)))  # obstacle geometry at ~50 Hz
    total_steps = sum(len(paths) * g.shape[0] for g in mic_groups)
    step = 0
    outs = []
    for mics in mic_groups:
        mics = np.asarray(mics, float)
        out = np.zeros((mics.shape[0], n_blocks * hop), dtype=np.float32)  # float32: memory of long multi-array renders
        centre = mics.mean(axis=0)
        for _name, sign, off, rho, axis, plane in paths:
            # emission time for the array centre and geometry of obstacles
            tau_c = np.linalg.norm(sign * trajectory.at(t_r) + off - centre, axis=-1) / c
            for _ in range(3):
                tau_c = np.linalg.norm(sign * trajectory.at(t_r - tau_c) + off - centre, axis=-1) / c
            src = trajectory.at(t_r - tau_c)
            img = sign * src + off
            if axis >= 0:
                with np.errstate(divide="ignore", invalid="ignore"):
                    u = (plane - centre[axis]) / (img[:, axis] - centre[axis])
                refl_pt = centre + u[:, None] * (img - centre)
                legs = [(src, refl_pt), (refl_pt, np.broadcast_to(centre, src.shape))]
            else:
                legs = [(src, np.broadcast_to(centre, src.shape))]
            delta, atten, vertex, lead = _obstacle_terms(legs, img, centre, obstacles, centres, c, floor_z, dec)
            has_vertex = np.all(np.isfinite(vertex), axis=-1)
            l_centre = np.linalg.norm(img - centre, axis=-1) + delta
            gain_b = 10.0 ** (-(alpha[:, None] * l_centre[None, :] + atten) / 20.0)  # (n_b, n_c)
            # band-weighted source for this path, on the emission-time axis
            t_e_c = t_r - tau_c
            n_src = source_pa_1m.size
            n_sb = -(-n_src // hop)
            t_src_c = source_t0_s + np.arange(n_sb + 1) * hop / fs
            yp = np.zeros(n_sb * hop, np.float32)
            for b in range(len(centres)):
                gb = np.interp(t_src_c, t_e_c, gain_b[b])
                if np.ptp(gb) < 1e-9 * max(gb[0], 1e-30):
                    yp[:n_src] += gb[0] * bands[b]
                else:
                    yp[:n_src] += _lin_up(gb.astype(np.float32), 0, n_sb, hop, fr32)[:n_src] * bands[b]
            yp = yp[:n_src]
            xp = np.concatenate([np.zeros(pad_lo, np.float32), yp, np.zeros(pad_hi, np.float32)])
            for m in range(mics.shape[0]):
                mic = mics[m]
                if has_vertex.any():
                    # diffracted arrival from the edge V; else the straight (image) path + delta
                    l_geo = np.linalg.norm(img - mic, axis=-1) + delta
                    l_dif = lead + np.linalg.norm(np.nan_to_num(vertex) - mic, axis=-1)
                    l_mic = np.where(has_vertex, l_dif, l_geo)
                    tau = l_mic / c
                else:
                    tau = np.linalg.norm(sign * trajectory.at(t_r - tau_c) + off - mic, axis=-1) / c
                    for _ in range(2):
                        tau = np.linalg.norm(sign * trajectory.at(t_r - tau) + off - mic, axis=-1) / c
                    l_mic = tau * c + delta
                    tau = l_mic / c
                g = rho / np.maximum(l_mic, 1e-3)
                read_c = (t_r - tau - source_t0_s) * fs + pad_lo
                for k0 in range(0, n_blocks, chunk_blocks):
                    nb = min(chunk_blocks, n_blocks - k0)
                    pos = _lin_up(read_c, k0, nb, hop, fr)
                    gg = _lin_up(g.astype(np.float32), k0, nb, hop, fr32)
                    out[m, k0 * hop:(k0 + nb) * hop] += gg * _lagrange_read(xp, pos)
                step += 1
                if progress is not None:
                    progress(step / total_steps)
        outs.append(out[:, :n_samples])
    return outs
