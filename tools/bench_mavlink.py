#!/usr/bin/env python3
"""Latency from an estimate to its message on the wire (issue 5: median <= 1 ms).

For each configuration, N estimates are published to a Bridge whose autopilot output is a
plain UDP socket owned by this script (it heartbeats like an autopilot, so the bridge is
ready). Latency = time from calling ``Bridge.publish(estimate)`` to the datagram holding the
first external-nav message being readable on the receiving socket (encode + pack + sendto +
loopback + wake-up), measured with ``time.perf_counter_ns``. The bridge runs on a simulated
clock stepped 33 ms per estimate so that its rate control (>= 22 ms spacing) passes every
estimate without sleeping. Medians, because the machine is shared (2 cores).

    python tools/bench_mavlink.py [--n 2000] [--recovery 5]

``--recovery N`` also measures, N times each, how long after a mock autopilot reboots (UDP
and TCP) or comes back from a 2 s absence (peer timeout 0.5 s) its first accepted position
arrives, with estimates published at 30 Hz of wall time.
"""

from __future__ import annotations

import argparse
import socket
import time

import numpy as np

from aim_mav.mavlink._dialect import mavlink, new_mav
from aim_mav.mavlink.bridge import Bridge
from aim_mav.mavlink.clock import SimulatedClock
from aim_mav.records import Estimate
from aim_mav.config import GeodeticOrigin


def _estimate(i: int) -> Estimate:
    t = i / 30.0
    return Estimate(t_s=t, position_m=(1.0 + 0.01 * i, 2.0, 1.5), velocity_m_s=(0.3, 0.0, 0.0),
                    covariance=np.diag([0.01, 0.01, 0.04, 0.04, 0.04, 0.04]), motion="horizontal", los=True,
                    quality=0.9)


def bench(flavor: str, *, n: int, tlog: str | None, signing: bool, adsb: bool) -> np.ndarray:
    m = mavlink()
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    rx.settimeout(1.0)
    port = rx.getsockname()[1]
    origin = GeodeticOrigin(47.4, 8.5, 488.0) if adsb else None
    br = Bridge([f"udpout:127.0.0.1:{port}"], flavor=flavor, clock=SimulatedClock(), tlog=tlog, origin=origin,
                wait_for_origin=False, signing_key=bytes(32) if signing else None, heartbeat_hz=1.0)
    ap = new_mav(1, 1)
    if signing:
        ap.signing.secret_key = bytes(32)
        ap.signing.sign_outgoing = True
        ap.signing.timestamp = int((time.time() - 1420070400) * 1e5)
    br.start()
    _, addr = rx.recvfrom(65535)  # the bridge's first heartbeat tells us where it is
    rx.sendto(bytes(m.MAVLink_heartbeat_message(2, 3, 0, 0, 3, 3).pack(ap)), addr)
    if not br.wait_ready(3.0):
        raise SystemExit("bridge did not become ready")
    parser = new_mav(255, 0)
    want = "VISION_POSITION_ESTIMATE" if flavor == "ardupilot" else "ODOMETRY"
    lat = []
    for i in range(n):
        br.clock.set_s(1.0 + i / 30.0)
        e = _estimate(i)
        t0 = time.perf_counter_ns()
        r = br.publish(e)
        while True:
            data = rx.recv(65535)
            t1 = time.perf_counter_ns()
            msgs = parser.parse_buffer(data) or []
            if any(x.get_type() == want for x in msgs):
                break
        assert r.sent
        lat.append((t1 - t0) * 1e-6)
    br.close()
    rx.close()
    return np.array(lat)


def recovery(kind: str, event: str) -> float:
    import threading

    from aim_mav.mavlink.clock import MonotonicClock
    from aim_mav.mavlink.mock import MockAutopilot

    origin = GeodeticOrigin(47.4, 8.5, 488.0)
    with MockAutopilot(f"{kind}:127.0.0.1:0", flavor="ardupilot") as ap:
        with Bridge([ap.connect_url], flavor="ardupilot", origin=origin, clock=MonotonicClock(),
                    peer_timeout_s=0.5) as br:
            if not br.wait_ready(3.0):
                raise SystemExit("bridge did not become ready")
            stop = threading.Event()

            def pub() -> None:
                i = 0
                while not stop.is_set():
                    br.publish(_estimate(i))
                    i += 1
                    time.sleep(1 / 30)

            t = threading.Thread(target=pub, daemon=True)
            t.start()
            time.sleep(0.5)
            if event == "reboot":
                ap.reboot()
            else:
                ap.pause()
                time.sleep(2.0)
                ap.resume()
            t0 = time.monotonic()
            dt = float("inf")
            while time.monotonic() - t0 < 5.0:
                later = [p for p in ap.report().positions if p.received_mono_s > t0]
                if later:
                    dt = later[0].received_mono_s - t0
                    break
                time.sleep(0.005)
            stop.set()
            t.join(1.0)
    return dt


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, default=2000)
    ap.add_argument("--recovery", type=int, default=0, metavar="N", help="also measure recovery N times per case")
    args = ap.parse_args()
    import tempfile

    rows = []
    with tempfile.TemporaryDirectory() as d:
        for flavor in ("ardupilot", "px4"):
            for tlog, signing, adsb, label in ((False, False, False, "plain"), (True, False, True, "tlog+adsb"),
                                               (True, True, True, "tlog+adsb+signing")):
                lat = bench(flavor, n=args.n, tlog=f"{d}/{flavor}{label}.tlog" if tlog else None, signing=signing,
                            adsb=adsb)
                rows.append((flavor, label, lat))
    print(f"estimate -> first ext-nav message readable on a loopback UDP socket, n={args.n} per row")
    print(f"{'flavor':10} {'config':20} {'median ms':>10} {'p90 ms':>8} {'p99 ms':>8} {'max ms':>8}")
    for flavor, label, lat in rows:
        print(f"{flavor:10} {label:20} {np.median(lat):10.3f} {np.percentile(lat, 90):8.3f} "
              f"{np.percentile(lat, 99):8.3f} {lat.max():8.3f}")
    worst = max(float(np.median(x[2])) for x in rows)
    print(f"worst median {worst:.3f} ms: {'PASS' if worst <= 1.0 else 'FAIL'} (issue 5: <= 1 ms)")
    if args.recovery:
        print(f"\nfirst accepted position after the autopilot is back, n={args.recovery} per row")
        print(f"{'link':8} {'event':22} {'median s':>9} {'max s':>7}")
        worst_s = 0.0
        for kind in ("udpin", "tcpin"):
            for event in ("reboot", "gone 2 s, back"):
                xs = np.array([recovery(kind, event) for _ in range(args.recovery)])
                worst_s = max(worst_s, float(xs.max()))
                print(f"{kind[:3]:8} {event:22} {np.median(xs):9.3f} {xs.max():7.3f}")
        print(f"worst {worst_s:.3f} s: {'PASS' if worst_s <= 2.0 else 'FAIL'} (issue 5: reconnect within 2 s)")


if __name__ == "__main__":
    main()
