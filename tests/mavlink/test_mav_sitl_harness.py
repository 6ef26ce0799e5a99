"""The SITL harness itself (sitl_tests/harness.py), run against the mock autopilot over TCP,
so that the code the SITL tests depend on is exercised here even without a SITL binary."""

from __future__ import annotations

import importlib.util
import sys
from collections import deque
from pathlib import Path

from aim_mav.mavlink.bridge import Bridge
from aim_mav.mavlink.mock import MockAutopilot

HARNESS = Path(__file__).resolve().parents[2] / "sitl_tests" / "harness.py"


def _harness():
    spec = importlib.util.spec_from_file_location("aim_sitl_harness", HARNESS)
    mod = importlib.util.module_from_spec(spec)
    sys.modules["aim_sitl_harness"] = mod
    spec.loader.exec_module(mod)
    return mod


def test_harness_against_mock(rng):
    h = _harness()
    seen = h.Seen()
    sent: deque = deque()
    with MockAutopilot("tcpin:127.0.0.1:0", flavor="ardupilot") as ap:
        with Bridge([ap.connect_url], flavor="ardupilot", origin=h.HOME, on_message=seen.on_message) as br:
            assert br.wait_ready(3.0)
            h.request_interval(br, 193, 10.0)
            h.stream_truth(br, seen, rng, duration_s=2.0, sent=sent)
            err = h.position_error_m(seen, sent, window_s=1.0)
    assert any("using external nav" in t for t in seen.texts)
    assert seen.ekf_flags and seen.ekf_flags[-1] & 0x18 == 0x18
    assert err < 0.1   # the mock echoes what it accepted: only the sampling offset remains
    assert 50 < len(sent) <= 61 and ap.report().n_rejected == 0
