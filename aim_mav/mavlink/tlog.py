"""Telemetry log (tlog): what we send and what we receive, in order.

Format (pymavlink/QGroundControl/Mission Planner ``.tlog``): per message, an 8-byte
big-endian UNIX time in microseconds followed by the raw MAVLink frame, nothing else.
pymavlink's ``mavutil.mavlogfile`` / ``mavlogdump.py``, MAVExplorer and UAV Log Viewer open it.

Crash safety: every record is written and flushed to the OS immediately (one ``write`` +
``flush`` per frame, a few µs), so a crash of our process loses nothing; an OS crash loses at
most what the kernel had not yet written. ``fsync_interval_s`` (default 1 s) bounds that too.
"""

from __future__ import annotations

import os
import struct
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

from aim_mav.errors import LinkError

__all__ = ["TlogWriter", "TlogRecord", "read_tlog"]

_STAMP = struct.Struct(">Q")


class TlogWriter:
    """Append ``(UNIX µs, raw frame)`` records; thread-safe; flushed per record."""

    def __init__(self, path: str | os.PathLike[str], *, fsync_interval_s: float = 1.0) -> None:
        self.path = Path(path)
        try:
            self._f = open(self.path, "ab", buffering=0)
        except OSError as err:
            raise LinkError(f"cannot open tlog {self.path} for writing: {err.strerror}") from err
        self._lock = threading.Lock()
        self._fsync_interval_s = fsync_interval_s
        self._last_fsync = time.monotonic()
        self.n_records = 0
        self._last_us = 0

    def write(self, frame: bytes, *, unix_us: int | None = None) -> None:
        with self._lock:
            if self._f.closed:
                return
            # stamped under the lock, never going back (a wall-clock step must not reorder the log)
            t = max(int(time.time() * 1e6) if unix_us is None else int(unix_us), self._last_us)
            self._last_us = t
            rec = _STAMP.pack(t) + bytes(frame)
            self._f.write(rec)  # unbuffered: one syscall, in the OS page cache at once
            self.n_records += 1
            now = time.monotonic()
            if now - self._last_fsync >= self._fsync_interval_s:
                os.fsync(self._f.fileno())
                self._last_fsync = now

    def close(self) -> None:
        with self._lock:
            if not self._f.closed:
                os.fsync(self._f.fileno())
                self._f.close()

    def __enter__(self) -> TlogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


@dataclass(frozen=True)
class TlogRecord:
    unix_us: int
    frame: bytes
    msg_type: str     # e.g. "VISION_POSITION_ESTIMATE", or "BAD_DATA"
    src_system: int
    src_component: int


def read_tlog(path: str | os.PathLike[str]) -> Iterator[TlogRecord]:
    """Records of a tlog in file order (our own reader; pymavlink's reads it too)."""
    from aim_mav.mavlink._dialect import new_mav

    data = Path(path).read_bytes()
    i = 0
    while i + 8 < len(data):
        (t,) = _STAMP.unpack_from(data, i)
        i += 8
        mav = new_mav(255, 0)
        start = i
        msgs = None
        # frame length: v2 header byte 1 is payload length, flag bit 0 of byte 2 = signed
        if data[i] == 0xFD and i + 3 <= len(data):
            n = 10 + data[i + 1] + 2 + (13 if data[i + 2] & 0x01 else 0)
        elif data[i] == 0xFE and i + 2 <= len(data):
            n = 6 + data[i + 1] + 2
        else:
            raise LinkError(f"{path}: byte {i}: not a MAVLink frame start (0x{data[i]:02x})")
        frame = data[start:start + n]
        i = start + n
        msgs = mav.parse_buffer(frame) or []
        m = msgs[0] if msgs else None
        yield TlogRecord(
            unix_us=int(t), frame=bytes(frame),
            msg_type=m.get_type() if m is not None else "BAD_DATA",
            src_system=m.get_srcSystem() if m is not None and m.get_type() != "BAD_DATA" else 0,
            src_component=m.get_srcComponent() if m is not None and m.get_type() != "BAD_DATA" else 0,
        )
