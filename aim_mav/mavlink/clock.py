"""One clock for every MAVLink timestamp (DESIGN.md, MAVLink bridge rule 2).

Every ``usec``/``time_usec`` we send and every TIMESYNC ``tc1``/``ts1`` comes from one
:class:`LinkClock`: monotonic, unique (each reading is strictly greater than the previous
one) and non-zero. :class:`MonotonicClock` reads ``time.monotonic_ns()``;
:class:`SimulatedClock` is driven by the caller, so a 60 s stream can be checked against an
autopilot's rate rules in well under a second of wall time (tests, replay without
``--realtime``).
"""

from __future__ import annotations

import threading
import time

__all__ = ["LinkClock", "MonotonicClock", "SimulatedClock"]


class LinkClock:
    """Base: :meth:`now_us` is strictly increasing and > 0; :meth:`now_ns` shares its state."""

    def __init__(self) -> None:
        self._last_us = 0
        self._lock = threading.Lock()

    def _raw_us(self) -> int:
        raise NotImplementedError

    def now_us(self) -> int:
        """Microseconds; each call returns more than the previous one (by >= 1 µs)."""
        with self._lock:
            t = max(self._raw_us(), self._last_us + 1, 1)
            self._last_us = t
            return t

    def now_ns(self) -> int:
        """The same clock in nanoseconds (TIMESYNC uses ns)."""
        return self.now_us() * 1000

    def peek_s(self) -> float:
        """Current time in seconds without consuming a unique tick (for rate decisions)."""
        with self._lock:
            return max(self._raw_us(), self._last_us) * 1e-6


class MonotonicClock(LinkClock):
    """``time.monotonic_ns()`` in µs (never zero: offset by 1 s)."""

    def _raw_us(self) -> int:
        return time.monotonic_ns() // 1000 + 1_000_000


class SimulatedClock(LinkClock):
    """A clock the caller sets: ``clock.set_s(t)`` before each publish.

    Starts at ``start_s`` (default 1 s, so never zero). Setting it backwards is ignored
    (the clock stays monotonic).
    """

    def __init__(self, start_s: float = 1.0) -> None:
        super().__init__()
        if not start_s > 0:
            raise ValueError(f"{start_s=} must be > 0 (MAVLink timestamps are non-zero)")
        self._sim_us = int(round(start_s * 1e6))

    def set_s(self, t_s: float) -> None:
        with self._lock:
            self._sim_us = max(self._sim_us, int(round(t_s * 1e6)))

    def advance_s(self, dt_s: float) -> None:
        with self._lock:
            self._sim_us += max(0, int(round(dt_s * 1e6)))

    def _raw_us(self) -> int:
        return self._sim_us
