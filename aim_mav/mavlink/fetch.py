"""Read all parameters of an autopilot over MAVLink (PARAM_REQUEST_LIST, then re-request gaps)."""

from __future__ import annotations

import time

from aim_mav.errors import LinkError
from aim_mav.mavlink._dialect import mavlink, new_mav
from aim_mav.mavlink.transport import open_transport

__all__ = ["fetch_params"]


def fetch_params(
    url: str, *, timeout_s: float = 10.0, system_id: int = 255, component_id: int = 190,
    target_system: int | None = None, signing_key: bytes | None = None,
) -> tuple[dict[str, float], int]:
    """Return ``({NAME: value}, autopilot_type)`` of the first autopilot heard on ``url``.

    Waits for its HEARTBEAT, sends PARAM_REQUEST_LIST, collects PARAM_VALUE until
    ``param_count`` names arrived (missing indices are re-requested one by one with
    PARAM_REQUEST_READ). Raises :class:`LinkError` naming what did not arrive in time.
    """
    m = mavlink()
    t = open_transport(url)
    mav = new_mav(system_id, component_id)
    rx = new_mav(system_id, component_id)
    if signing_key is not None:
        for x in (mav, rx):
            x.signing.secret_key = signing_key
            x.signing.timestamp = int((time.time() - 1420070400) * 1e5)
        mav.signing.sign_outgoing = True

    def send(msg) -> None:
        t.send(bytes(msg.pack(mav)))
        mav.seq = (mav.seq + 1) % 256

    def pump(wait_s: float):
        for data in t.recv(wait_s):
            for msg in rx.parse_buffer(data) or []:
                if msg.get_type() != "BAD_DATA":
                    yield msg

    end = time.monotonic() + timeout_s
    target = target_system
    ap_type = None
    next_hb = 0.0
    try:
        while ap_type is None:
            if time.monotonic() > end:
                raise LinkError(f"{url}: no autopilot HEARTBEAT within {timeout_s:.0f} s")
            if time.monotonic() >= next_hb:
                next_hb = time.monotonic() + 1.0
                send(m.MAVLink_heartbeat_message(m.MAV_TYPE_GCS, m.MAV_AUTOPILOT_INVALID, 0, 0, m.MAV_STATE_ACTIVE, 3))
            for msg in pump(0.05):
                if msg.get_type() == "HEARTBEAT" and msg.autopilot != m.MAV_AUTOPILOT_INVALID:
                    if target is None or msg.get_srcSystem() == target:
                        target = msg.get_srcSystem()
                        ap_type = msg.autopilot
        assert target is not None
        params: dict[str, float] = {}
        by_index: dict[int, str] = {}
        count: int | None = None
        send(m.MAVLink_param_request_list_message(target, 0))
        last_rx = time.monotonic()
        while count is None or len(by_index) < count:
            now = time.monotonic()
            if now > end:
                got = len(by_index)
                raise LinkError(f"{url}: got {got} of {count if count is not None else '?'} parameters in {timeout_s:.0f} s")
            for msg in pump(0.05):
                if msg.get_type() == "PARAM_VALUE" and msg.get_srcSystem() == target:
                    name = msg.param_id if isinstance(msg.param_id, str) else msg.param_id.decode("ascii", "replace")
                    name = name.rstrip("\x00")
                    params[name] = float(msg.param_value)
                    count = msg.param_count
                    if 0 <= msg.param_index < 65535:
                        by_index[msg.param_index] = name
                    last_rx = time.monotonic()
            if count is not None and time.monotonic() - last_rx > 0.3:  # a gap: ask for what is missing
                for i in [i for i in range(count) if i not in by_index][:20]:
                    send(m.MAVLink_param_request_read_message(target, 0, b"", i))
                last_rx = time.monotonic()
        return params, int(ap_type)
    finally:
        t.close()
