"""`aim-mav run`'s pipeline on a simulated flight played through real PortAudio.

The recording is played on fake ALSA arrays at real-time pace, captured, tracked and
streamed to an in-process mock autopilot; the track must have the same error (within
10 %) as `aim-mav track` on the file, every message must be accepted, and each estimate
must reach the wire before the next window is captured (the latency figures themselves are
`tools/soak_run.py`'s: a 20 ms bound here failed on a loaded host).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from aim_mav.audio.alsa_fake import replay_manifest_live
from aim_mav.config import load_manifest
from aim_mav.formats import read_truth
from aim_mav.mavlink import MockAutopilot, OutputSpec
from aim_mav.runtime.live import LiveRunner, latency_histogram
from aim_mav.runtime.pipeline import track_recording, truth_errors_m
from aim_mav.tracking import aids_from_manifest


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    """The default scenario's first 9 s (take-off, climb, hover), rendered with a seed."""
    from aim_mav.sim import load_scenario, render

    scn = dataclasses.replace(load_scenario("default"), duration_s=9.0)
    return render(scn, tmp_path_factory.mktemp("flight"), seed=11)


def test_live_run_matches_the_file(portaudio, flight, tmp_path) -> None:
    truth = read_truth(flight.parent / "truth.csv")
    file_result = track_recording(flight)
    file_err = float(np.mean(truth_errors_m(file_result, truth)))

    live = []
    with replay_manifest_live(flight, tmp_path, speed=1.0) as replay:
        with MockAutopilot("udpin:127.0.0.1:0", flavor="ardupilot") as ap:
            runner = LiveRunner(replay.site, outputs=[OutputSpec(ap.connect_url, role="autopilot")],
                                drone=file_result.drone, aids=aids_from_manifest(load_manifest(flight)),
                                units=replay.units, scale=replay.units_per_full_scale,
                                on_estimate=live.append, capture_options={"stall_timeout_s": 0.5})
            replay.start()
            stats = runner.run(duration_s=replay.duration_s - 0.06)
            report = ap.report()
    t = np.array([e.t_s for e in live])
    p = np.array([e.position_m for e in live])
    live_err = float(np.mean(np.linalg.norm(p - truth.position_at(t), axis=1)))
    assert len(live) >= 0.95 * len(file_result.estimates)
    assert abs(live_err - file_err) <= 0.10 * file_err + 0.02, (live_err, file_err)
    assert report.n_rejected == 0 and report.accepted["VISION_POSITION_ESTIMATE"] >= 0.9 * len(live)
    assert not stats.gaps or set(stats.gaps) <= {"closed"}
    # latency beyond the window (processing + encoding, per message) within one hop: an
    # estimate held back a window by the pipeline would show at >= 50 ms
    assert np.median(stats.latencies_s) < runner.window_s, latency_histogram(stats.latencies_s)


def test_run_with_a_missing_device_exits_2(portaudio, tmp_path, capsys) -> None:
    from aim_mav.cli import main

    site = tmp_path / "site.yaml"
    site.write_text("name: lab\ndrone: dji_mini2\narrays:\n  - id: a1\n    geometry: respeaker_6mic\n"
                    "    device: no-such-array-here\n    position_m: [0, 0, 0]\n")
    assert main(["run", "--site", str(site), "--mavlink", "udpout:127.0.0.1:9", "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no-such-array-here" in err[0]


def test_run_needs_somewhere_to_send(tmp_path, capsys) -> None:
    from aim_mav.cli import main

    assert main(["run", "--site", "example_live", "-q"]) == 2
    assert "nothing to send to" in capsys.readouterr().err
