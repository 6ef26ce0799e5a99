"""Paper Fig. 10: behind a shelf the DoA of a moving drone wanders; in LoS it follows the truth.

DoA by an independent SRP-PHAT over azimuth (in the array plane, 1 deg grid, 50 ms Hann
windows, 200 Hz-4 kHz) on the paper's hall with and without the shelf in front of the
array (params/sites/paper_lab_los.yaml, paper_lab_nlos.yaml).
"""

from __future__ import annotations

import numpy as np
import pytest

from aim_mav.config import Node, load_geometry
from aim_mav.sim import render_audio
from aim_mav.sim.scenario import scenario_from_node

FS = 48000
WIN = 2400


def srp_azimuth_deg(x: np.ndarray, mics: np.ndarray, c: float) -> np.ndarray:
    az = np.radians(np.arange(0.0, 360.0, 1.0))
    u = np.stack([np.cos(az), np.sin(az), np.zeros_like(az)], -1)
    f = np.fft.rfftfreq(WIN, 1.0 / FS)
    band = (f > 200.0) & (f < 4000.0)
    pairs = [(i, j) for i in range(len(mics)) for j in range(i + 1, len(mics))]
    # plane wave from u: mic i hears it (m_j - m_i).u / c later than mic j
    tau = np.stack([-(mics[i] - mics[j]) @ u.T / c for i, j in pairs])  # (n_pairs, n_az)
    steer = np.exp(2j * np.pi * tau[:, :, None] * f[band][None, None, :])
    n = x.shape[1] // WIN
    frames = x[:, : n * WIN].reshape(x.shape[0], n, WIN) * np.hanning(WIN)
    spec = np.fft.rfft(frames, axis=-1)[:, :, band]  # (n_mics, n_win, n_f)
    cs = np.stack([spec[i] * np.conj(spec[j]) for i, j in pairs])
    cs /= np.abs(cs) + 1e-30
    power = np.einsum("paf,pwf->wa", steer, cs).real
    return np.degrees(az[np.argmax(power, axis=1)])


@pytest.fixture(scope="module")
def errors():
    mics = load_geometry("respeaker_6mic").mics_m
    out = {}
    for site in ("paper_lab_los", "paper_lab_nlos"):
        scn = scenario_from_node(Node({
            "name": site, "site": site, "drone": "dji_mini2", "start_m": [7.0, 6.0, 1.5],
            "plan": [{"horizontal": {"dx_m": 4.0, "speed_m_s": 1.0}}],
            "noise": {"ambient_db": 35.0, "mic_self_noise_db": 35.0},
        }, source=site), relative_to=None)
        res = render_audio(scn, seed=5)
        az = srp_azimuth_deg(res.audio["a1"], mics, 343.2)
        t = (np.arange(az.size) + 0.5) * WIN / FS
        centre = np.asarray(scn.site.arrays[0].position_m)
        p = res.flight.position_at(t - np.linalg.norm(res.flight.position_at(t) - centre, axis=1) / 343.2)
        true = np.degrees(np.arctan2(p[:, 1] - centre[1], p[:, 0] - centre[0]))
        out[site] = ((az - true + 180.0) % 360.0) - 180.0
    return out


def test_los_doa_follows_the_moving_drone(errors):
    e = errors["paper_lab_los"]
    assert abs(np.mean(e)) < 2.0 and np.std(e) < 2.0, (np.mean(e), np.std(e))


def test_nlos_doa_wanders_behind_the_shelf(errors):
    los, nlos = errors["paper_lab_los"], errors["paper_lab_nlos"]
    assert np.std(nlos) > 3.0 * max(np.std(los), 1.0), (np.std(nlos), np.std(los))
    # erratic, not just biased: window-to-window jumps (the residual about the trend)
    assert np.std(np.diff(nlos)) > 3.0 * max(np.std(np.diff(los)), 1.0)
