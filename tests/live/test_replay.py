"""A simulated flight played on fake arrays and captured live equals the recording.

This is the live half of the issue's "same error as `aim-mav track` on the file": the
capture layer must hand the front end the recording's samples (int16-quantised), on the
recording's clock, so the front end's output is the same as on the file.
"""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from aim_mav.audio.alsa_fake import replay_manifest_live
from aim_mav.audio.live import CaptureWindow, SiteCapture
from aim_mav.audio.recording import read_wav
from aim_mav.cli import main
from aim_mav.config import load_manifest

SCENARIO = """\
name: live_short
site: lab_small
drone: dji_mini2
sample_rate_hz: 48000
start_m: [4.0, 2.5, 1.0]
start_yaw_deg: 90.0
plan:
  - hover: {duration_s: 0.5}
  - horizontal: {dx_m: 1.0, speed_m_s: 1.0}
noise:
  ambient_db: 35.0
  mic_self_noise_db: 35.0
"""


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    """A 3.3 s simulated flight (seeded), rendered by `aim-mav simulate`."""
    d = tmp_path_factory.mktemp("flight")
    (d / "short.yaml").write_text(textwrap.dedent(SCENARIO))
    assert main(["simulate", str(d / "short.yaml"), "-o", str(d / "rec"), "--seed", "7", "-q"]) == 0
    return d / "rec" / "manifest.yaml"


@pytest.mark.parametrize("feeders_in_process", [False, True], ids=["feeder-thread", "feeder-process"])
def test_replayed_flight_is_captured_as_recorded(portaudio, flight, tmp_path, feeders_in_process):
    from aim_mav.frontend import FrontEnd, iter_frames

    m = load_manifest(flight)
    arr = m.arrays[0]
    _, wav = read_wav(arr.wav_path, units=m.units)
    with replay_manifest_live(flight, tmp_path, speed=2.0, feeders_in_process=feeders_in_process) as replay:
        assert replay.units == "pascal"
        with SiteCapture(replay.site, sample_rate_hz=m.sample_rate_hz, stall_timeout_s=0.3) as cap:
            replay.start()
            wins, gaps = [], []
            n_expected = (wav.shape[1] - 2400) // 2400 + 1
            while len(wins) < n_expected:
                item = cap.next(timeout_s=2.0)
                assert item is not None, f"capture stopped after {len(wins)} of {n_expected} windows"
                (wins if isinstance(item, CaptureWindow) else gaps).append(item)
    assert not gaps
    k = replay.units_per_full_scale
    lsb = k / 32768.0
    fe_live = FrontEnd(arr.placement.geometry, sample_rate_hz=m.sample_rate_hz, speed_of_sound_m_s=m.speed_of_sound_m_s,
                       drone=m.drone, units="pascal")
    fe_file = FrontEnd(arr.placement.geometry, sample_rate_hz=m.sample_rate_hz, speed_of_sound_m_s=m.speed_of_sound_m_s,
                       drone=m.drone, units="pascal")
    az_live, az_file, bpf_live, bpf_file = [], [], [], []
    for w, (t_file, x_file) in zip(wins, iter_frames(wav[list(arr.placement.channels)], m.sample_rate_hz)):
        assert w.t_s == pytest.approx(t_file, abs=1e-9)      # the recording's clock
        x_live = w.frame * k
        # int16 quantisation: within half an LSB, plus the rounding of float32 capture frames
        # (2^-24 of each value, twice: the sample and its scaling)
        assert np.max(np.abs(x_live - x_file)) <= 0.5 * lsb + 2.0**-23 * np.max(np.abs(x_file))
        o_live, o_file = fe_live.process(w.t_s, x_live), fe_file.process(t_file, x_file)
        if o_live.doa is not None and o_file.doa is not None:
            az_live.append(o_live.doa.azimuth_rad)
            az_file.append(o_file.doa.azimuth_rad)
        if o_live.bpf is not None and o_file.bpf is not None:
            bpf_live.append(o_live.bpf.bpf_hz)
            bpf_file.append(o_file.bpf.bpf_hz)
    assert len(az_live) >= 0.8 * len(wins)
    d_az = np.angle(np.exp(1j * (np.array(az_live) - np.array(az_file))))
    assert np.max(np.abs(np.degrees(d_az))) < 0.5
    np.testing.assert_allclose(bpf_live, bpf_file, atol=0.5, equal_nan=True)
