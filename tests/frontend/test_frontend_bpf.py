"""BPF: sub-Hz precision, octave guards, families, real recordings."""

import numpy as np
import pytest

import frontend_synth as synth
from aim_mav.frontend import BpfAnalyzer, BpfConfig, iter_frames

FS = 48000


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
