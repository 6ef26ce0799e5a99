"""Faults: the peer vanishes and returns, reboots, the UDP link loses 20 %, garbage arrives,
signing. The bridge keeps running, reconnects within 2 s, never sends a stale pose, and the
tlog holds every frame sent and received.

"Peer gone for 10 s": over UDP really 10 s with the default 3 s peer timeout; over TCP
compressed (peer timeout 0.5 s, away 1.5 s: three timeouts, the same code path).
"""

from __future__ import annotations

import socket
import threading
import time
from collections import Counter

import numpy as np
import pytest

from aim_mav.mavlink._dialect import mavlink, new_mav
from aim_mav.mavlink.bridge import Bridge, OutputSpec
from aim_mav.mavlink.clock import SimulatedClock
from aim_mav.mavlink.mock import MockAutopilot
from aim_mav.mavlink.stream import stream_estimates
from aim_mav.mavlink.tlog import read_tlog

from .mavwire import RawSender

KEY = bytes(range(32))


class LivePublisher:
    """Publishes estimates at 30 Hz of wall time from a thread; remembers what was sent, when."""

    def __init__(self, bridge: Bridge, estimates) -> None:
        self.bridge = bridge
        self.it = iter(estimates)
        self.sent: dict[int, float] = {}   # time_usec -> wall time of publish
        self.results: Counter[str] = Counter()
        self._stop = threading.Event()
        self._t = threading.Thread(target=self._run, daemon=True)

    def _run(self) -> None:
        next_t = time.monotonic()
        for e in self.it:
            if self._stop.is_set():
                return
            now = time.monotonic()
            r = self.bridge.publish(e)
            self.results[r.reason] += 1
            if r.sent:
                self.sent[r.time_usec] = now
            next_t += 1 / 30
            time.sleep(max(0.0, next_t - time.monotonic()))

    def __enter__(self):
        self._t.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._t.join(2.0)


def _first_accept_after(ap: MockAutopilot, t_mono: float, timeout_s: float = 4.0) -> float:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        later = [p for p in ap.report().positions if p.received_mono_s > t_mono]
        if later:
            return later[0].received_mono_s - t_mono
        time.sleep(0.01)
    return float("inf")


def _assert_never_stale(ap: MockAutopilot, pub: LivePublisher, max_age_s: float = 0.1) -> None:
    pos = ap.report().positions
    usecs = [p.time_usec for p in pos]
    assert usecs == sorted(usecs) and len(set(usecs)) == len(usecs)
    for p in pos:
        assert p.time_usec in pub.sent                       # only what was published...
        assert p.received_mono_s - pub.sent[p.time_usec] < max_age_s  # ...and arrived fresh


def _assert_tlog_complete(path, bridge: Bridge, *, by_type: bool = True) -> None:
    recs = list(read_tlog(path))
    st = bridge.status()
    assert len(recs) == sum(st.sent.values()) + sum(o.frames_in for o in st.outputs)
    if by_type:  # (not with fuzz: spoofed frames may claim our own ids)
        ours = Counter(r.msg_type for r in recs if r.src_component == 197)
        assert ours == Counter(st.sent)


@pytest.mark.parametrize("kind,gone_s,timeout_s", [("udpin", 10.0, 3.0), ("tcpin", 1.5, 0.5)])
def test_peer_gone_and_back(kind, gone_s, timeout_s, origin, estimates, tmp_path):
    """UDP: really 10 s away with the default 3 s peer timeout; TCP: compressed (1.5 s, 0.5 s)."""
    with MockAutopilot(f"{kind}:127.0.0.1:0", flavor="ardupilot") as ap:
        br = Bridge([ap.connect_url], flavor="ardupilot", origin=origin, peer_timeout_s=timeout_s,
                    tlog=tmp_path / "t.tlog").start()
        try:
            assert br.wait_ready(3.0)
            with LivePublisher(br, estimates()) as pub:
                time.sleep(0.5)
                ap.pause()
                t_gone = time.monotonic()
                time.sleep(gone_s)
                st = br.status().outputs[0]
                assert not st.peer_alive and st.link_losses == 1
                assert pub.results["not ready"] > 0          # stopped sending while away
                ap.resume()
                t_back = time.monotonic()
                dt = _first_accept_after(ap, t_back)
                time.sleep(0.3)
            assert dt < 2.0, f"reconnected after {dt:.2f} s"
            assert br.alive()
            _assert_never_stale(ap, pub)
            gone = [p for p in ap.report().positions if t_gone + 0.05 < p.received_mono_s < t_back]
            assert not gone
            r = ap.report()
            assert r.n_rejected == 0, r.rejected
        finally:
            br.close()
    _assert_tlog_complete(tmp_path / "t.tlog", br)


@pytest.mark.parametrize("kind", ["udpin", "tcpin"])
def test_peer_reboots(kind, origin, estimates, tmp_path):
    with MockAutopilot(f"{kind}:127.0.0.1:0", flavor="px4") as ap:
        br = Bridge([ap.connect_url], flavor="px4", origin=origin, tlog=tmp_path / "t.tlog").start()
        try:
            assert br.wait_ready(3.0)
            with LivePublisher(br, estimates()) as pub:
                time.sleep(0.5)
                ap.reboot()                         # new sequence, new boot time, origin forgotten
                t_reboot = time.monotonic()
                dt = _first_accept_after(ap, t_reboot)
                time.sleep(0.3)
            assert dt < 2.0, f"back after {dt:.2f} s"
            st = br.status().outputs[0]
            assert st.origin_reported and (st.reboots_detected == 1 or st.reconnects == 1)
            r = ap.report()
            assert r.reboots == 1 and r.origin is not None      # origin sent again after the reboot
            # at most the few messages in flight during the reboot hit the origin-less EKF
            assert sum(r.rejected.values()) <= 3, r.rejected
            _assert_never_stale(ap, pub)
            assert br.alive()
        finally:
            br.close()
    _assert_tlog_complete(tmp_path / "t.tlog", br)


class LossyRelay:
    """UDP relay between a bridge and a mock that drops ``loss`` of datagrams each way."""

    def __init__(self, target_port: int, loss: float, rng: np.random.Generator) -> None:
        self.a = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)   # bridge side
        self.a.bind(("127.0.0.1", 0))
        self.b = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)   # mock side
        self.b.bind(("127.0.0.1", 0))
        for s in (self.a, self.b):
            s.settimeout(0.01)
        self.target = ("127.0.0.1", target_port)
        self.loss, self.rng = loss, rng
        self.client = None
        self.passed = Counter()
        self.dropped = Counter()
        self._stop = threading.Event()
        self._t = threading.Thread(target=self._run, daemon=True)

    @property
    def port(self) -> int:
        return self.a.getsockname()[1]

    def _run(self) -> None:
        import select

        while not self._stop.is_set():
            r, _, _ = select.select([self.a, self.b], [], [], 0.01)
            for s in r:
                data, addr = s.recvfrom(65535)
                way = "up" if s is self.a else "down"
                if s is self.a:
                    self.client = addr
                if self.rng.random() < self.loss:
                    self.dropped[way] += 1
                    continue
                self.passed[way] += 1
                if s is self.a:
                    self.b.sendto(data, self.target)
                elif self.client is not None:
                    self.a.sendto(data, self.client)

    def __enter__(self):
        self._t.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._t.join(1.0)
        self.a.close()
        self.b.close()


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_twenty_percent_udp_loss(flavor, origin, estimates, rng, tmp_path):
    with MockAutopilot("udpin:127.0.0.1:0", flavor=flavor) as ap, LossyRelay(ap.port, 0.2, rng) as relay:
        with Bridge([f"udpout:127.0.0.1:{relay.port}"], flavor=flavor, origin=origin, clock=SimulatedClock(),
                    origin_retry_s=0.1, tlog=tmp_path / "t.tlog") as br:
            assert br.wait_ready(5.0)
            s = stream_estimates(br, estimates(t_end_s=20.0))
            time.sleep(0.3)
            r = ap.report()
            assert br.alive()
        per = 2 if flavor == "ardupilot" else 1
        loss = relay.dropped["up"] / (relay.dropped["up"] + relay.passed["up"])
    assert 0.15 < loss < 0.25
    assert s.n_sent == s.n_estimates == 600                     # nothing held back...
    assert 0.70 * s.n_sent * per < r.n_accepted < 0.90 * s.n_sent * per   # ...80 % arrive
    assert r.n_rejected == 0, r.rejected                        # and what arrives is valid
    usecs = [p.time_usec for p in r.positions]
    assert usecs == sorted(usecs) and len(set(usecs)) == len(usecs)
    _assert_tlog_complete(tmp_path / "t.tlog", br)


def _fuzz_frames(rng: np.random.Generator, n: int) -> list[bytes]:
    """Half random bytes, half mutated real frames (bit flips, truncation, re-CRC'd payloads)."""
    from pymavlink.generator.mavcrc import x25crc

    m = mavlink()
    mav = new_mav(1, 1)
    seeds = [
        m.MAVLink_heartbeat_message(2, 3, 0, 0, 3, 3), m.MAVLink_timesync_message(0, 123),
        m.MAVLink_timesync_message(5, 6), m.MAVLink_gps_global_origin_message(1, 2, 3),
        m.MAVLink_system_time_message(1, 2), m.MAVLink_statustext_message(6, b"hello"),
        m.MAVLink_param_value_message(b"X", 1.0, 9, 1, 0),
        m.MAVLink_vision_position_estimate_message(1, 0, 0, 0, 0, 0, 0, [0.0] * 21, 0),
    ]
    frames = [bytes(x.pack(mav)) for x in seeds]
    out = []
    for i in range(n):
        kind = i % 4
        if kind == 0:
            out.append(rng.integers(0, 256, size=int(rng.integers(1, 300)), dtype=np.uint8).tobytes())
        else:
            f = bytearray(frames[int(rng.integers(len(frames)))])
            if kind == 1:   # bit flips
                for _ in range(int(rng.integers(1, 4))):
                    f[int(rng.integers(len(f)))] ^= 1 << int(rng.integers(8))
            elif kind == 2:  # truncate / extend
                f = f[: int(rng.integers(1, len(f)))] if rng.random() < 0.5 else f + rng.bytes(int(rng.integers(1, 40)))
            else:           # random payload with a *valid* CRC, random sysid/compid/msgid of known ones
                plen = f[1]
                f[10:10 + plen] = rng.bytes(plen)
                f[5] = int(rng.integers(0, 256))        # sysid
                f[6] = int(rng.integers(0, 256))        # compid
                msgid = f[7] | f[8] << 8 | f[9] << 16
                crc = x25crc(bytes(f[1:10 + plen]))
                crc.accumulate(bytes([m.mavlink_map[msgid].crc_extra]))
                f[10 + plen:12 + plen] = crc.crc.to_bytes(2, "little")
            out.append(bytes(f))
    return out


def test_ten_thousand_random_and_mutated_frames(origin, estimates, rng, tmp_path):
    with MockAutopilot("udpin:127.0.0.1:0", flavor="ardupilot") as ap:
        with Bridge([ap.connect_url, OutputSpec("udpin:127.0.0.1:0", role="gcs")], flavor="ardupilot", origin=origin,
                    clock=SimulatedClock(), tlog=tmp_path / "t.tlog") as br:
            assert br.wait_ready(3.0)
            port = br.local_ports()[1]
            frames = _fuzz_frames(rng, 10_000)
            fuzzer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            ests = list(estimates(t_end_s=20.0))
            sent = 0
            for i, f in enumerate(frames):          # garbage interleaved with a live stream
                fuzzer.sendto(f, ("127.0.0.1", port))
                if i % 16 == 0 and sent < len(ests):
                    br.clock.set_s(ests[sent].t_s + 1.0)
                    sent += br.publish(ests[sent]).sent
                if i % 64 == 0:
                    time.sleep(0.001)
            fuzzer.close()
            time.sleep(0.5)
            assert br.alive()
            st = br.status()
            assert st.outputs[1].bad_frames > 1000          # garbage seen and counted...
            assert st.outputs[1].frames_in > 100            # ...valid-CRC frames parsed...
            assert st.outputs[0].peer_alive                 # ...and the autopilot link untouched
            r = ap.report()
            # still streaming afterwards
            br.clock.set_s(100.0)
            e = ests[-1]
            res = br.publish(type(e)(t_s=1000.0, position_m=e.position_m, velocity_m_s=e.velocity_m_s,
                                     covariance=e.covariance, motion=e.motion, los=True, quality=0.9))
            assert res.sent
    assert sent == len(ests) == 600 and r.n_accepted == 2 * sent and r.n_rejected == 0, r.rejected
    _assert_tlog_complete(tmp_path / "t.tlog", br, by_type=False)


def test_signing_both_ends_accepts_and_unsigned_incoming_is_ignored(origin, estimates, tmp_path):
    key_file = tmp_path / "key.hex"
    key_file.write_text(KEY.hex() + "\n")
    from aim_mav.mavlink.bridge import load_signing_key

    key = load_signing_key(key_file)
    assert key == KEY
    with MockAutopilot("udpin:127.0.0.1:0", flavor="ardupilot", signing_key=key) as ap:
        with Bridge([ap.connect_url, OutputSpec("udpin:127.0.0.1:0", role="gcs")], flavor="ardupilot",
                    origin=origin, clock=SimulatedClock(), signing_key=key) as br:
            assert br.wait_ready(3.0)
            s = stream_estimates(br, estimates(t_end_s=5.0))
            # an unsigned intruder on the GCS port: heartbeat, fake origin, timesync
            intruder = RawSender(f"udpout:127.0.0.1:{br.local_ports()[1]}", system_id=1, component_id=1)
            m = mavlink()
            for _ in range(5):
                intruder.send(m.MAVLink_heartbeat_message(2, 3, 0, 0, 3, 3))
                intruder.send(m.MAVLink_timesync_message(0, 42))
            time.sleep(0.3)
            got_back = intruder.pump(0.2)
            intruder.close()
            st = br.status()
            r = ap.report()
    assert r.n_accepted == 2 * s.n_sent == 300 and r.n_rejected == 0
    assert st.outputs[1].unsigned_rejected == 10 and st.outputs[1].frames_in == 0
    assert not [x for x in got_back if x.get_type() == "TIMESYNC"]   # no answer to an unsigned request
    assert all(not isinstance(x, bytes) for x in got_back)


def test_mock_with_key_rejects_unsigned_bridge(origin, estimates):
    with MockAutopilot("udpin:127.0.0.1:0", flavor="ardupilot", signing_key=KEY) as ap:
        with Bridge([ap.connect_url], flavor="ardupilot", origin=origin, clock=SimulatedClock()) as br:
            time.sleep(0.3)
            br.publish(next(iter(estimates())))
            time.sleep(0.2)
            r = ap.report()
    assert r.heartbeats_received == 0 and r.unsigned_rejected >= 1 and r.n_accepted == 0


def test_signing_key_file_errors(tmp_path):
    from aim_mav.errors import ConfigError
    from aim_mav.mavlink.bridge import load_signing_key

    p = tmp_path / "k"
    p.write_text("abcd")
    with pytest.raises(ConfigError, match="signing key is 2 bytes; MAVLink 2 signing needs 32"):
        load_signing_key(p)
    p.write_text("zz" * 32)
    with pytest.raises(ConfigError, match="32 raw bytes or 64 hex characters"):
        load_signing_key(p)
    with pytest.raises(ConfigError, match="no such signing key file"):
        load_signing_key(tmp_path / "none")


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_reboot_right_after_boot_is_detected(flavor, origin, estimates):
    """Its boot clock has barely moved (time_boot_ms ~0 before and after): the slow boot clock
    or the restarted sequence still gives the reboot away, and the origin is sent again."""
    for _ in range(3):
        with MockAutopilot("udpin:127.0.0.1:0", flavor=flavor) as ap:
            with Bridge([ap.connect_url], flavor=flavor, origin=origin) as br:
                assert br.wait_ready(3.0)
                time.sleep(0.3)
                ap.reboot()
                assert _wait_for(lambda: ap.report().origin is not None and br.status().outputs[0].origin_reported,
                                 2.0), "origin not re-sent and acknowledged after the reboot"
                st = br.status().outputs[0]
        assert st.reboots_detected >= 1 and st.origin_reported


def _wait_for(pred, timeout_s):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.01)
    return False
