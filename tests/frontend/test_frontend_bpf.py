"""BPF: sub-Hz precision, octave guards, families, real recordings."""

import numpy as np
import pytest

import frontend_synth as synth
from aim_mav.frontend import BpfAnalyzer, BpfConfig, iter_frames

FS = 48000


def _comb_peaks(rng, f0_hz: float, levels_db: dict[int, float], *, pad_factor: int):
    """Peaks of 0.1 s of a harmonic comb (harmonic k at levels_db[k] dB) over a faint noise floor."""
    from aim_mav.frontend import bpf_spectrum, find_peaks

    t = np.arange(4800) / FS
    x = sum(10 ** (lv / 20) * np.sin(2 * np.pi * f0_hz * k * t + k) for k, lv in levels_db.items())
    x = x + 1e-3 * rng.standard_normal(len(t))
    p, bin_hz = bpf_spectrum(x, FS, pad_factor=pad_factor)
    return find_peaks(p, bin_hz, len(x), lo_hz=36, hi_hz=8000, snr_db=8)


def _mono(rng, rotors, *, duration_s=1.0, snr_db=None, **kw):
    x = synth.render(rng, np.zeros((1, 3)), np.array([1.0, 0, 0]), fs=FS, duration_s=duration_s, rotors=rotors,
                     ambient_db=None, self_noise_db=None, broadband_db=-40.0, **kw)[0]
    if snr_db is not None:
        x = x + rng.standard_normal(len(x)) * np.sqrt(np.mean(x**2) / 10 ** (snr_db / 10) * (FS / 2) / 4000.0)
    return x


def test_single_family_bpf_within_half_a_hertz(rng):
    x = _mono(rng, (synth.Rotor(331.7),) * 4, rpm_jitter=0.0, snr_db=20.0)
    an = BpfAnalyzer(FS, search_hz=(200, 520))
    est = [an.update(fr[0]) for _, fr in iter_frames(x, FS)]
    err = [abs(e.bpf_hz - 331.7) for e in est]
    assert np.median(err) < 0.5
    assert all(e.n_peaks == 1 for e in est[2:]) or np.mean([e.n_peaks == 1 for e in est]) > 0.9


def test_strong_shaft_line_does_not_halve_the_bpf(rng):
    # once-per-revolution line 6 dB ABOVE the BPF (as in one of the motor clips)
    x = _mono(rng, (synth.Rotor(240.0),), rpm_jitter=0.0, shaft_line_db=6.0, snr_db=20.0)
    an = BpfAnalyzer(FS)  # generic search range, no profile
    est = [an.update(fr[0]).bpf_hz for _, fr in iter_frames(x, FS)]
    assert np.median(np.abs(np.array(est) - 240.0)) < 1.0


def test_two_families_are_split(rng):
    rotors = (synth.Rotor(315.0), synth.Rotor(315.0), synth.Rotor(345.0), synth.Rotor(345.0))
    x = _mono(rng, rotors, rpm_jitter=0.0, snr_db=15.0)
    an = BpfAnalyzer(FS, search_hz=(200, 520))
    est = [an.update(fr[0]) for _, fr in iter_frames(x, FS)]
    two = [e for e in est if e.n_peaks == 2]
    assert len(two) >= 0.9 * len(est)
    lo = np.median([e.peaks_hz[0] for e in two])
    hi = np.median([e.peaks_hz[1] for e in two])
    assert abs(lo - 315.0) < 1.5 and abs(hi - 345.0) < 1.5


def test_silence_gives_no_bpf():
    an = BpfAnalyzer(FS)
    e = an.update(np.zeros(2400))
    assert np.isnan(e.bpf_hz) and e.n_peaks == 0


def _clip(path, **kw):
    from aim_mav.audio import read_wav

    fs, x = read_wav(path)
    an = BpfAnalyzer(fs, **kw)
    per_frame = np.array([an.update(fr[0]).bpf_hz for _, fr in iter_frames(x[0], fs)])
    cfg = kw.pop("config", BpfConfig())
    whole = BpfConfig(**{**cfg.__dict__, "window_s": x.shape[1] / fs})
    ref = BpfAnalyzer(fs, config=whole, **kw).update(x[0]).bpf_hz
    return ref, per_frame


@pytest.mark.filterwarnings("ignore::scipy.io.wavfile.WavFileWarning")
@pytest.mark.parametrize("clip", ["40000", "48000", "56000", "60000", "64000"])
def test_crazyflie_median_bpf_within_half_a_percent_of_whole_clip_fit(shared_data, clip):
    from aim_mav.config import load_drone

    prof = load_drone("crazyflie21")
    ref, v = _clip(shared_data / "crazyflie_propellers" / f"{clip}.wav", search_hz=prof.bpf_range_hz, n_blades=prof.n_blades)
    assert 640.0 < ref < 830.0  # the BPF, not the shaft line at half of it
    assert abs(np.nanmedian(v) / ref - 1.0) < 0.005


def _throttle_ratios(shared_data, **kw) -> tuple[np.ndarray, np.ndarray]:
    """Per motor clip: median BPF over k x throttle (k: the median BPF per % throttle), and
    the share of its windows that give a BPF."""
    rows = []
    for f in sorted((shared_data / "motor_throttle_clips").glob("*.wav")):
        thr = int(f.stem.split("_")[-2].rstrip("pct"))
        _, v = _clip(f, **kw)
        rows.append((thr, np.nanmedian(v), np.mean(np.isfinite(v))))
    k = np.median([b / t for t, b, _ in rows])
    return np.array([b / (k * t) for t, b, _ in rows]), np.array([s for _, _, s in rows])


@pytest.mark.filterwarnings("ignore::scipy.io.wavfile.WavFileWarning")
def test_motor_clips_bpf_proportional_to_throttle_without_octave_jumps(shared_data):
    # search band from the motor's rating: 1300 KV on 3S -> <= 240 rev/s -> BPF <= 480 Hz
    ratios, _ = _throttle_ratios(shared_data, search_hz=(40.0, 480.0))
    assert np.all((ratios > 0.75) & (ratios < 1.33)), ratios


def test_two_families_15hz_apart_at_10db_snr(rng):
    lo, hi = 322.5, 337.5
    x = _mono(rng, (synth.Rotor(lo),) * 2 + (synth.Rotor(hi),) * 2, duration_s=2.0, snr_db=10.0)
    an = BpfAnalyzer(FS, search_hz=(200, 520), n_blades=2)
    est = [an.update(fr[0]) for _, fr in iter_frames(x, FS)][2:]  # after the 0.1 s window has filled
    two = [e for e in est if e.n_peaks == 2]
    assert len(two) >= 0.9 * len(est)
    assert np.median([abs(e.peaks_hz[0] - lo) for e in two]) < 1.5
    assert np.median([abs(e.peaks_hz[1] - hi) for e in two]) < 1.5


def test_single_family_at_10db_snr_is_not_split(rng):
    x = _mono(rng, (synth.Rotor(330.0),) * 4, duration_s=3.0, snr_db=10.0)
    an = BpfAnalyzer(FS, search_hz=(200, 520), n_blades=2)
    est = [an.update(fr[0]) for _, fr in iter_frames(x, FS)]
    assert np.mean([e.n_peaks == 1 for e in est]) >= 0.95


def test_continuity_keeps_the_track_when_the_odd_harmonics_vanish(rng):
    # a 240 Hz BPF whose odd harmonics are 30 dB down looks like a shaft line of 480 Hz:
    # alone, octave guard (i) promotes it; with the previous BPF at 241 Hz continuity wins
    from aim_mav.frontend import estimate_bpf

    peaks = _comb_peaks(rng, 240.0, {1: 0, 2: -3, 3: -30, 4: -6, 5: -30, 6: -9, 7: -30, 8: -12}, pad_factor=2)
    assert estimate_bpf(peaks, search_hz=(80, 1500)).bpf_hz == pytest.approx(480.0, abs=0.5)
    assert estimate_bpf(peaks, search_hz=(80, 1500), previous_hz=241.0).bpf_hz == pytest.approx(240.0, abs=0.3)


def _lines(rng, f0, levels_db, *, tones=(), noise=0.02, duration_s=2.0):
    """A harmonic comb (level k-1 in ``levels_db`` for harmonic k) plus lone tones, white noise."""
    t = np.arange(int(duration_s * FS)) / FS
    x = noise * rng.standard_normal(len(t))
    for k, lv in enumerate(levels_db, start=1):
        x += 10 ** (lv / 20) * np.sin(2 * np.pi * k * f0 * t + rng.uniform(0, 2 * np.pi))
    for f, lv in tones:
        x += 10 ** (lv / 20) * np.sin(2 * np.pi * f * t + rng.uniform(0, 2 * np.pi))
    return x


def test_strong_lone_whine_and_pwm_lines_do_not_beat_a_weaker_comb(rng):
    # a 100 Hz BPF comb (4 harmonics, -3 dB each) in noise; 12 dB above its BPF line a lone
    # motor whine at 953 Hz (no harmonics) and a PWM line at 7712 Hz with sidebands at
    # +-m 350 Hz (electrical frequency): with 8 harmonics per candidate ~957 Hz collected the
    # whine and the kHz lines and won; scored on its first 4 harmonics, as a comb, it cannot
    tones = [(953.0, 12.0), (7712.0, 12.0)] + [(7712.0 + 350.0 * m, 6.0) for m in (-3, -2, -1, 1)]
    x = _lines(rng, 100.0, (0, -3, -6, -9), tones=tones, noise=0.5)
    an = BpfAnalyzer(FS)  # generic search range, no profile
    est = np.array([an.update(fr[0]).bpf_hz for _, fr in iter_frames(x, FS)])
    assert np.mean(np.abs(est - 100.0) < 1.0) >= 0.9


def test_a_steeply_falling_comb_is_not_promoted_an_octave(rng):
    # levels 0/-6/-12/-18 dB: the 3rd harmonic is a quarter of the 2nd's power; compared with
    # its even neighbours (not with the sum of all even harmonics) it is no shaft-comb gap
    x = _lines(rng, 100.0, (0, -6, -12, -18), noise=0.05)
    an = BpfAnalyzer(FS)
    est = np.array([an.update(fr[0]).bpf_hz for _, fr in iter_frames(x, FS)])
    assert np.mean(np.abs(est - 100.0) < 0.5) >= 0.95


def test_continuity_keeps_a_2_blade_track_when_the_3rd_shaft_harmonic_is_strongest(rng):
    # shaft comb of 300 Hz whose 3rd line (900 Hz) is 2 dB above the BPF (600 Hz): alone the
    # window cannot tell a 2-blade BPF from a 3-blade one; the track at 601 Hz keeps 600 Hz
    from aim_mav.frontend import estimate_bpf

    levels = {1: -20, 2: 0, 3: 2, 4: -8, 5: -10, 6: -6, 7: -14, 8: -10, 9: -12, 10: -16, 11: -18, 12: -14}
    peaks = _comb_peaks(rng, 300.0, levels, pad_factor=1)
    assert estimate_bpf(peaks, search_hz=(80, 1500), previous_hz=601.0).bpf_hz == pytest.approx(600.0, abs=0.5)
    assert estimate_bpf(peaks, search_hz=(80, 1500), previous_hz=899.0).bpf_hz == pytest.approx(900.0, abs=0.5)


@pytest.mark.filterwarnings("ignore::scipy.io.wavfile.WavFileWarning")
@pytest.mark.parametrize("clip", ["40000", "48000", "56000", "60000", "64000"])
def test_crazyflie_generic_range_median_bpf_within_half_a_percent(shared_data, clip):
    # no profile: the shaft line (~327 Hz at 40000) and the strong 3rd shaft harmonic are in
    # the generic 80-1500 Hz range; the reference is the profile's whole-clip fit
    from aim_mav.config import load_drone

    prof = load_drone("crazyflie21")
    ref, _ = _clip(shared_data / "crazyflie_propellers" / f"{clip}.wav", search_hz=prof.bpf_range_hz, n_blades=prof.n_blades)
    _, v = _clip(shared_data / "crazyflie_propellers" / f"{clip}.wav")
    assert abs(np.nanmedian(v) / ref - 1.0) < 0.005


@pytest.mark.filterwarnings("ignore::scipy.io.wavfile.WavFileWarning")
def test_motor_clips_generic_range_bpf_proportional_to_throttle(shared_data):
    # no rating: 80-1500 Hz holds the 20-30 % clips' motor whine (~0.8-0.95 kHz) and the
    # analysis reaches their PWM lines (~7.7 kHz); the BPF must still follow the throttle
    ratios, with_bpf = _throttle_ratios(shared_data)
    assert np.all(with_bpf > 0.6), with_bpf
    assert np.all((ratios > 0.75) & (ratios < 1.33)), ratios


def test_a_doubled_track_gives_way_to_a_stronger_fundamental(rng):
    # a 330 Hz comb with falling levels read while the track is at 2 x 330 Hz (an octave
    # error): the 330 Hz line is stronger than the track's 660 Hz line, so the track yields
    from aim_mav.frontend import estimate_bpf

    peaks = _comb_peaks(rng, 330.0, {1: 0, 2: -2, 3: -5, 4: -7, 5: -9, 6: -11, 7: -13, 8: -15}, pad_factor=1)
    assert estimate_bpf(peaks, search_hz=(80, 1500), previous_hz=661.0).bpf_hz == pytest.approx(330.0, abs=0.5)
