"""Fig. 7 of the paper, measured: one BPF peak family in hover and vertical motion, two in
yaw and horizontal motion (incl. the steady front/back split at cruise speed).

The analysis is independent of aim_mav's front end: a 2 s Hann window, zero-padded
long FFT, the power spectrum around the BPF and its 2nd harmonic smoothed with a Gaussian
of 1.5 Hz x k (rpm jitter smears each rotor's line over about +-1 Hz per harmonic), and the
peaks within 10 dB of the strongest with at least 3 dB prominence counted.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter1d
from scipy.signal import find_peaks

from aim_mav.config import Node
from aim_mav.sim import render_audio
from aim_mav.sim.scenario import scenario_from_node

FS = 48000
HOVER = 328.0


def scenario(plan: list, start=(0.0, 0.0, 2.0), frame_drone="dji_mini2") -> dict:
    return {
        "name": "spectra",
        # array abeam of the flight, 30 m away: Doppler below 0.05 %
        "site": {"name": "free", "arrays": [{"id": "a1", "geometry": "respeaker_6mic", "position_m": [4.0, 30.0, 1.0]}]},
        "drone": frame_drone,
        "start_m": list(start),
        "plan": plan,
        "flight": {"accel_m_s2": 2.0},
        "noise": {"mic_self_noise_db": 0.0},
    }


CASES = {
    # motion: (plan, analysis window (s), expected number of peak families)
    "hover": ([{"hover": {"duration_s": 3.0}}], (0.8, 2.8), 1),
    "vertical": ([{"vertical": {"dz_m": 4.0, "speed_m_s": 1.0}}], (1.2, 3.2), 1),
    "yaw": ([{"yaw": {"angle_deg": 450, "rate_deg_s": 120}}], (1.5, 3.5), 2),
    "horizontal": ([{"horizontal": {"dx_m": 8.0, "speed_m_s": 2.0}}], (1.7, 3.7), 2),
}


def peak_families(x: np.ndarray, k: int) -> tuple[int, np.ndarray]:
    n_fft = 16 * x.size
    spec = np.abs(np.fft.rfft(x * np.hanning(x.size), n_fft)) ** 2
    f = np.fft.rfftfreq(n_fft, 1.0 / FS)
    band = (f > 0.85 * k * HOVER) & (f < 1.15 * k * HOVER)
    df = f[1] - f[0]
    p = gaussian_filter1d(spec[band], 1.5 * k / df)
    db = 10 * np.log10(p / p.max())
    idx, _ = find_peaks(db, height=-10.0, prominence=3.0)
    return len(idx), f[band][idx]


@pytest.fixture(scope="module")
def renders():
    out = {}
    for motion, (plan, window, _) in CASES.items():
        scn = scenario_from_node(Node(scenario(plan), source=f"<{motion}>"), relative_to=None)
        res = render_audio(scn, seed=11)
        a, b = (int(w * FS) for w in window)
        out[motion] = (res.audio["a1"][0, a:b], res.flight, window)
    return out


@pytest.mark.parametrize("motion", list(CASES))
@pytest.mark.parametrize("k", [1, 2])
def test_number_of_bpf_peak_families(renders, motion, k):
    x, _, _ = renders[motion]
    n, freqs = peak_families(x, k)
    assert n == CASES[motion][2], (motion, k, freqs)


@pytest.mark.parametrize("motion", ["yaw", "horizontal"])
def test_split_peaks_sit_at_the_rotor_pair_bpfs(renders, motion):
    """The two fundamentals measured are the two rotor pairs' mean BPFs (within 1.5 Hz)."""
    x, st, (t0, t1) = renders[motion]
    _, freqs = peak_families(x, 1)
    sel = (st.t_s >= t0) & (st.t_s <= t1)
    bpf = st.rotor_bpf_hz[:, sel].mean(axis=1)
    pairs = ((0, 1), (2, 3)) if motion == "horizontal" else ((0, 2), (1, 3))  # front/rear, CCW/CW
    want = np.sort([bpf[list(p)].mean() for p in pairs])
    assert np.all(np.abs(np.sort(freqs) - want) < 1.5), (freqs, want, bpf)
