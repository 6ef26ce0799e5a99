"""A hand-driven MAVLink sender for the tests: craft any message, good or broken."""

from __future__ import annotations

import time
from typing import Any

from aim_mav.mavlink._dialect import mavlink, new_mav
from aim_mav.mavlink.transport import open_transport


class RawSender:
    """Speaks to a mock autopilot from component 197, MAVLink 2 (or 1 on request)."""

    def __init__(self, url: str, *, system_id: int = 1, component_id: int = 197) -> None:
        self.t = open_transport(url)
        self.mav = new_mav(system_id, component_id)
        self.rx = new_mav(255, 0)
        self.received: list[Any] = []

    def send(self, msg: Any, *, mavlink1: bool = False) -> None:
        buf = msg.pack(self.mav, force_mavlink1=mavlink1)
        self.mav.seq = (self.mav.seq + 1) % 256
        self.t.send(bytes(buf))

    def pump(self, duration_s: float = 0.05) -> list[Any]:
        end = time.monotonic() + duration_s
        out = []
        while time.monotonic() < end:
            for data in self.t.recv(0.01):
                out += [m for m in (self.rx.parse_buffer(data) or []) if m.get_type() != "BAD_DATA"]
        self.received += out
        return out

    def wait_for(self, msg_type: str, timeout_s: float = 3.0) -> Any:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            for m in self.pump(0.02):
                if m.get_type() == msg_type:
                    return m
        raise AssertionError(f"no {msg_type} within {timeout_s} s")

    def hello(self, *, origin: tuple[float, float, float] | None = (47.4, 8.5, 488.0), timeout_s: float = 6.0) -> None:
        """Heartbeat at 1 Hz, as a companion computer does, until the autopilot's comes back
        (one datagram lost, or a busy host, must not fail a test), then set the origin."""
        m = mavlink()
        end = time.monotonic() + timeout_s
        while True:
            self.send(m.MAVLink_heartbeat_message(m.MAV_TYPE_ONBOARD_CONTROLLER, m.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))
            try:
                self.wait_for("HEARTBEAT", timeout_s=min(1.0, max(end - time.monotonic(), 0.02)))
                break
            except AssertionError:
                if time.monotonic() >= end:
                    raise AssertionError(f"no HEARTBEAT within {timeout_s} s") from None
        if origin is not None:
            lat, lon, alt = origin
            self.send(m.MAVLink_set_gps_global_origin_message(1, int(lat * 1e7), int(lon * 1e7), int(alt * 1000)))
            self.wait_for("GPS_GLOBAL_ORIGIN")

    def close(self) -> None:
        self.t.close()


class Listener(RawSender):
    """A GCS-like endpoint bound on a free UDP port (``udpin``): point a bridge output at :attr:`url`."""

    def __init__(self, *, system_id: int = 255, component_id: int = 190) -> None:
        super().__init__("udpin:127.0.0.1:0", system_id=system_id, component_id=component_id)

    @property
    def url(self) -> str:
        return f"udpout:127.0.0.1:{self.t.local_port()}"

    def heartbeat(self) -> None:
        m = mavlink()
        self.send(m.MAVLink_heartbeat_message(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, 4, 3))
