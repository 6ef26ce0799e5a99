"""Pacing a stream of estimates into a :class:`~aim_mav.mavlink.bridge.Bridge`.

``stream_estimates(bridge, estimates, realtime=False)`` drives the bridge's
:class:`~aim_mav.mavlink.clock.SimulatedClock` from each estimate's ``t_s`` (so a 60 s
recording goes out in as long as encoding takes, with the timestamps and spacing it would
have live: the mock autopilot judges rates on those timestamps). ``realtime=True`` sleeps to
recording pace instead (for a real autopilot or SITL; the bridge then uses its monotonic
clock).
"""

from __future__ import annotations

import time
from collections.abc import Iterable
from dataclasses import dataclass

from aim_mav.mavlink.bridge import Bridge
from aim_mav.mavlink.clock import SimulatedClock
from aim_mav.records import Estimate

__all__ = ["StreamSummary", "stream_estimates"]


@dataclass(frozen=True)
class StreamSummary:
    n_estimates: int
    n_sent: int
    dropped: dict[str, int]
    duration_s: float          # recording time covered
    wall_s: float


def stream_estimates(
    bridge: Bridge, estimates: Iterable[Estimate], *, realtime: bool = False, clock_offset_s: float = 1.0,
    yield_every: int = 8,
) -> StreamSummary:
    """Publish every estimate; return counts. Without ``realtime`` the bridge needs a SimulatedClock.

    ``clock_offset_s`` maps recording time to the simulated clock (t_clock = t_s + offset,
    > 0 so no timestamp is ever zero). Every ``yield_every`` estimates the thread sleeps 1 ms
    so that the receiver (an in-process mock) keeps pace, as it would at live rate.
    """
    if not realtime and not isinstance(bridge.clock, SimulatedClock):
        raise TypeError("stream_estimates(realtime=False) needs a Bridge built with clock=SimulatedClock()")
    n = sent = 0
    dropped: dict[str, int] = {}
    t0 = t1 = None
    wall0 = time.monotonic()
    for e in estimates:
        if t0 is None:
            t0 = e.t_s
        t1 = e.t_s
        if realtime:
            delay = (e.t_s - t0) - (time.monotonic() - wall0)
            if delay > 0:
                time.sleep(delay)
        else:
            bridge.clock.set_s(e.t_s - t0 + clock_offset_s)  # type: ignore[attr-defined]
        r = bridge.publish(e)
        n += 1
        if r.sent:
            sent += 1
        else:
            dropped[r.reason] = dropped.get(r.reason, 0) + 1
        if not realtime and yield_every and n % yield_every == 0:
            time.sleep(0.001)
    return StreamSummary(n, sent, dropped, 0.0 if t0 is None else float(t1 - t0), time.monotonic() - wall0)
