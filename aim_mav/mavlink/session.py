"""One call for the demo: stream estimates to an in-process mock autopilot and get its verdict.

::

    from aim_mav.mavlink import stream_to_mock
    result = stream_to_mock(estimates, flavor="ardupilot", origin=site.origin, tlog="demo.tlog",
                            gcs=["udpout:127.0.0.1:14550"])      # QGroundControl on this machine
    print(result.report.n_accepted, result.report.rejected)

Everything here is also available piecewise (:class:`~aim_mav.mavlink.mock.MockAutopilot`,
:class:`~aim_mav.mavlink.bridge.Bridge`, :func:`~aim_mav.mavlink.stream.stream_estimates`)
for pointing the same stream at a real autopilot: replace the mock's URL by the autopilot's.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

from aim_mav.config import GeodeticOrigin
from aim_mav.errors import LinkError
from aim_mav.mavlink.bridge import Bridge, BridgeStatus, OutputSpec
from aim_mav.mavlink.clock import MonotonicClock, SimulatedClock
from aim_mav.mavlink.messages import Flavor, MessageKind
from aim_mav.mavlink.mock import MockAutopilot, MockReport
from aim_mav.mavlink.stream import StreamSummary, stream_estimates
from aim_mav.records import Estimate

__all__ = ["MockStreamResult", "stream_to_mock"]


@dataclass(frozen=True)
class MockStreamResult:
    report: MockReport        # what the mock autopilot accepted / rejected, and why
    status: BridgeStatus      # what the bridge sent, dropped, and the events it raised
    summary: StreamSummary    # estimates in / sent, recording time covered, wall time
    tlog: Path | None


def stream_to_mock(
    estimates: Iterable[Estimate], *, flavor: Flavor = "ardupilot", origin: GeodeticOrigin | None,
    tlog: str | Path | None = None, gcs: Sequence[str] = (), realtime: bool = False,
    messages: Sequence[MessageKind] | None = None, listen: str = "udpin:127.0.0.1:0", ready_timeout_s: float = 5.0,
) -> MockStreamResult:
    """Start a mock ``flavor`` autopilot on ``listen``, bridge ``estimates`` to it (plus ADSB to
    each ``gcs`` connection string), and return the mock's report once everything has arrived.

    Without ``realtime`` the stream runs on a simulated clock (a minute of track in about a
    second); with it, at recording pace. ``origin`` None: no origin handshake and no ADSB (the
    mock is then told not to require one).
    """
    with MockAutopilot(listen, flavor=flavor, require_origin=origin is not None) as ap:
        outputs = [OutputSpec(ap.connect_url, role="autopilot")] + [OutputSpec(u, role="gcs") for u in gcs]
        clock = MonotonicClock() if realtime else SimulatedClock()
        with Bridge(outputs, flavor=flavor, origin=origin, clock=clock, tlog=tlog, messages=messages) as br:
            if not br.wait_ready(ready_timeout_s):
                raise LinkError(f"mock autopilot on {ap.connect_url} did not answer within {ready_timeout_s:.0f} s")
            summary = stream_estimates(br, estimates, realtime=realtime)
            per = max(1, len(br.messages))
            end = time.monotonic() + 2.0
            while time.monotonic() < end:  # let the last datagrams land
                r = ap.report()
                if r.n_accepted + r.n_rejected >= summary.n_sent * per:
                    break
                time.sleep(0.01)
            status = br.status()
        report = ap.report()
    return MockStreamResult(report, status, summary, Path(tlog) if tlog else None)
