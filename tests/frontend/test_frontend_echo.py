"""Echo cancellation before GCC-PHAT: a ceiling image must not lift a low drone's elevation."""

import numpy as np
import pytest

from aim_mav.config import Room, load_drone, load_geometry
from aim_mav.errors import ConfigError
from aim_mav.frontend import DoaConfig, DoaEstimator, EchoCanceller, iter_frames
from aim_mav.sim import Segment, fly, propagate, rotor_sound, self_noise
from aim_mav.sim.propagation import Trajectory

FS = 48000
C = 343.2
N = 2400


def _delayed(x: np.ndarray, delay_samples: float) -> np.ndarray:
    n = len(x)
    f = np.fft.rfftfreq(2 * n)
    return np.fft.irfft(np.fft.rfft(x, 2 * n) * np.exp(-2j * np.pi * f * delay_samples), 2 * n)[:n]


def test_one_echo_is_found_and_removed(rng):
    """x = s + b s(t - T), white s: the canceller finds T (sub-sample) and b, and the echo's
    correlation at lag T drops from b/(1+b^2) to nearly nothing."""
    s = rng.standard_normal((2, N + 2000))[:, 2000:]
    lag, b = np.array([311.4, 517.8]), np.array([0.35, 0.5])
    x = np.stack([s[m] + b[m] * _delayed(s[m], lag[m]) for m in range(2)])
    ec = EchoCanceller(sample_rate_hz=FS, n_samples=N, n_echo=1, search_hz=(500.0, 20000.0), apply_hz=(0.0, 24000.0))
    info = []
    y = ec(x, info=info)
    got_lag, got_b = info[0]
    np.testing.assert_allclose(got_lag, lag, atol=0.15)
    np.testing.assert_allclose(got_b, b, atol=0.08)
    for m in range(2):
        k = int(round(lag[m]))
        before = np.dot(x[m, k:], x[m, :-k]) / np.dot(x[m], x[m])
        after = np.dot(y[m, k:], y[m, :-k]) / np.dot(y[m], y[m])
        assert before > 0.15 and abs(after) < 0.1 * before, (before, after)


def test_no_echo_leaves_the_signal_almost_unchanged(rng):
    x = rng.standard_normal((3, N))
    ec = EchoCanceller(sample_rate_hz=FS, n_samples=N, n_echo=2)
    info = []
    y = ec(x, info=info)
    assert all(np.all(b < 0.2) for _, b in info), info  # nothing strong invented
    assert np.sqrt(np.mean((y - x) ** 2)) < 0.1 * np.sqrt(np.mean(x**2))


def test_silent_channel_passes_through(rng):
    x = np.zeros((2, N))
    x[0] = rng.standard_normal(N)
    y = EchoCanceller(sample_rate_hz=FS, n_samples=N)(x)
    assert np.all(np.isfinite(y)) and np.allclose(y[1], 0.0)


@pytest.mark.parametrize("bad", [dict(n_echo=-1), dict(lag_s=(0.01, 0.005)), dict(lag_s=(0.002, 0.04))])
def test_bad_echo_options_are_refused(bad):
    with pytest.raises(ConfigError, match="echo"):
        EchoCanceller(sample_rate_hz=FS, n_samples=N, **bad)


def _ceiling_scene(rng, source_m, *, duration_s=1.0):
    """DJI Mini 2 hovering in an 18 x 18 x 5 m hall with only the ceiling reflecting (0.4)
    and the floor (0.6); array on the floor (5 cm up), like the 10 m square LoS tune."""
    prof = load_drone("dji_mini2")
    st = fly([], prof, start_m=(0.0, 0.0, 1.5), rng=rng, duration_s=duration_s + 0.5)
    src = rotor_sound(st.t_s, st.rotor_bpf_hz, prof, sample_rate_hz=FS, t0_s=-0.2,
                      n_samples=int((duration_s + 0.4) * FS), rng=rng)
    g = load_geometry("respeaker_6mic")
    centre = np.array([9.0, 0.8, 0.05])
    room = Room((0.0, 0.0, 0.0), (18.0, 18.0, 5.0), {"ceiling": 0.4, "floor": 0.6})
    n = int(duration_s * FS)
    x = propagate(src, Trajectory.static(source_m), [g.mics_m + centre], sample_rate_hz=FS, n_samples=n,
                  speed_of_sound_m_s=C, source_t0_s=-0.2, room=room)[0].astype(float)
    v = np.asarray(source_m) - centre
    return g, x + self_noise(38.0, 6, n, rng), float(np.degrees(np.arcsin(v[2] / np.linalg.norm(v))))


def test_ceiling_image_does_not_lift_low_elevation(rng):
    """Drone 10-14 m away at 1.5 m (elevation 6-8 deg), ceiling image ~30 deg above it,
    ~7 ms later at amplitude ~0.3. Without echo cancellation the median per-frame
    elevation is 1.8-2.7 deg too high (measured); with it 0.2-1.6 deg (at least 40 %
    less in every scene; the floor image, coherent with the direct sound, limits a
    one-tap canceller). Asserted: the bias is there, and at least 30 % smaller."""
    med = {0: [], 2: []}
    for source in ((9.0, 14.0, 1.5), (2.0, 12.0, 1.5), (13.0, 10.0, 1.5)):
        g, x, el_true = _ceiling_scene(rng, source)
        for n_echo in med:
            est = DoaEstimator(g, sample_rate_hz=FS, speed_of_sound_m_s=C, n_samples=N,
                               config=DoaConfig(echo_cancel=n_echo))
            err = [np.degrees(est.estimate(est.spectra(fr)).elevation_rad) - el_true for _, fr in iter_frames(x, FS)]
            med[n_echo].append(float(np.median(err)))
    assert all(m > 1.2 for m in med[0]), med  # the scene really has the bias
    assert all(abs(m2) < 0.7 * m0 for m0, m2 in zip(med[0], med[2])), med


def test_half_rate_spectra_equal_the_full_rate_ones(rng):
    """The DoA band ends at fs/4, so the echo-cancelled frame is transformed at half the rate:
    the band bins equal those of the full-rate windowed transform of the same frame."""
    import scipy.fft as sfft

    s = rng.standard_normal(N + 600)
    x = np.stack([s[600 - k : 600 - k + N] + 0.4 * s[300 - k : 300 - k + N] for k in range(6)]).astype(np.float32)
    est = DoaEstimator(load_geometry("respeaker_6mic"), sample_rate_hz=FS, speed_of_sound_m_s=C, n_samples=N)
    assert est._decimate
    half = est.spectra(x, dc_free=True)
    full = sfft.rfft(est.echo(x) * est.window, est.n_fft, axis=-1)[:, est.bins]
    err = (np.abs(half - full) / np.abs(full).max(axis=1, keepdims=True)).max(axis=0)
    # white noise has as much power just above 12 kHz as below it: the last bins, whose
    # window lobes reach past fs/4, differ most (a drone's broadband falls with frequency)
    assert err[:-4].max() < 2e-4 and err.max() < 5e-3, err[-6:]
    # 44.1 kHz: the 12 kHz band edge is above fs/4, so the full-rate path is used
    assert not DoaEstimator(load_geometry("respeaker_6mic"), sample_rate_hz=44100, speed_of_sound_m_s=C, n_samples=2205)._decimate


def _rotor_like(rng, bpf_hz: float) -> np.ndarray:
    """White noise plus harmonics 3-36 of ``bpf_hz`` (random phases), N samples."""
    t = np.arange(N) / FS
    tone = sum(np.cos(2 * np.pi * k * bpf_hz * t + rng.uniform(0, 2 * np.pi)) for k in range(3, 37))
    return 0.1 * tone + rng.standard_normal(N)


def test_the_rotors_own_period_is_no_echo(rng):
    """A drone's sound is periodic at its BPF (four rotors' harmonics; the whitening's
    envelope is wider than their spacing): its autocorrelation peaks at 1 / BPF and its
    multiples whatever the room. Told the period, the canceller searches past those lags and
    finds the real echo; not told, the period takes the slot (the renders' second echo sat at
    146 samples, 48 kHz / 328 Hz, in most windows of the 18 m hall; the ceiling's went
    uncancelled)."""
    fs_bpf = 328.0
    s = _rotor_like(rng, fs_bpf)
    lag, b = 391.6, 0.3
    x = np.stack([s + b * _delayed(s, lag)] * 2)
    ec = EchoCanceller(sample_rate_hz=FS, n_samples=N, n_echo=1)
    blind, told = [], []
    ec(x, info=blind)
    ec(x, info=told, period_samples=FS / fs_bpf)
    period = FS / fs_bpf
    assert np.min(np.abs(blind[0][0][:, None] - period * np.arange(1, 4))) < 3.0, blind   # the period, not the echo
    np.testing.assert_allclose(told[0][0], lag, atol=0.3)
    np.testing.assert_allclose(told[0][1], b, atol=0.08)


def test_the_spectra_pass_the_bpf_to_the_canceller_only_when_asked(rng):
    """``DoaConfig.echo_skip_bpf``: :meth:`DoaEstimator.spectra` passes the BPF it is given
    on to the canceller (off by default: see README, development notes; ``FrontEnd`` gives
    it the previous window's); without a BPF yet nothing is left out."""
    fs_bpf = 328.0
    s = _rotor_like(rng, fs_bpf)
    x = np.stack([s + 0.3 * _delayed(s, 391.6 + m) for m in range(6)]).astype(np.float32)
    g = load_geometry("respeaker_6mic")
    spectra = {}
    for skip in (False, True):
        est = DoaEstimator(g, sample_rate_hz=FS, speed_of_sound_m_s=C, n_samples=N,
                           config=DoaConfig(echo_cancel=1, echo_skip_bpf=skip))
        spectra[skip] = [est.spectra(x, dc_free=True, bpf_hz=b) for b in (None, fs_bpf)]
    np.testing.assert_array_equal(spectra[False][0], spectra[False][1])   # off: the BPF is not used
    np.testing.assert_array_equal(spectra[False][0], spectra[True][0])    # on, no BPF yet: the same
    assert not np.allclose(spectra[True][0], spectra[True][1])            # on: another echo removed


def _unit(az_deg: float, el_deg: float) -> np.ndarray:
    az, el = np.radians(az_deg), np.radians(el_deg)
    return np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])


def test_echo_arrivals_give_the_delay_and_direction_of_each_echo(rng):
    """A drone 8 deg up, its ceiling echo 35 deg up from the same azimuth (491.3 samples
    later, b 0.3) and a wall's from behind (251.7 samples, b 0.25), as plane waves over the
    6-mic array, in rotor-like sound: each echo's delay at the centre comes back within 0.3
    samples and its in-plane direction within 0.03 (the rotors' period, 146 samples, left
    out: the BPF is given)."""
    g = load_geometry("respeaker_6mic")
    bpf = 328.0
    s = _rotor_like(rng, bpf)
    direct, ceiling, wall = _unit(60.0, 8.0), _unit(60.0, 35.0), _unit(200.0, 5.0)
    paths = ((direct, 0.0, 1.0), (ceiling, 491.3, 0.3), (wall, 251.7, 0.25))
    x = np.stack([sum(b * _delayed(s, lag - (u @ m) * FS / C) for u, lag, b in paths) for m in g.mics_m])
    est = DoaEstimator(g, sample_rate_hz=FS, speed_of_sound_m_s=C, n_samples=N)
    doa = est.estimate(est.spectra(x, bpf_hz=bpf))
    got = est.echo_arrivals(doa, bpf_hz=bpf)
    assert len(got) == 2, got
    for u, lag, _ in paths[1:]:
        e = min(got, key=lambda a: abs(a.delay_s * FS - lag))
        assert abs(e.delay_s * FS - lag) < 0.3, (lag, e)
        np.testing.assert_allclose(e.unit_xy, u[:2], atol=0.03)
        assert e.rms_s * FS < 0.5 and e.strength > 0.1
    # without the canceller there are none
    off = DoaEstimator(g, sample_rate_hz=FS, speed_of_sound_m_s=C, n_samples=N, config=DoaConfig(echo_cancel=0))
    assert off.echo_arrivals(off.estimate(off.spectra(x, bpf_hz=bpf)), bpf_hz=bpf) == ()
