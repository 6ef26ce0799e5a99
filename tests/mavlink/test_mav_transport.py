"""Transports named by connection strings: parsing, serial over a pseudo-terminal, TCP reconnect."""

from __future__ import annotations

import os
import time
import tty

import numpy as np
import pytest

from aim_mav.errors import LinkError
from aim_mav.mavlink._dialect import mavlink, new_mav
from aim_mav.mavlink.bridge import Bridge
from aim_mav.mavlink.transport import open_transport, parse_url
from aim_mav.records import Estimate


def test_parse_url():
    assert parse_url("udpout:127.0.0.1:14550").kind == "udpout"
    assert parse_url("udp:0.0.0.0:14550").kind == "udpin"
    assert parse_url("tcp:localhost:5760").port == 5760
    assert parse_url("/dev/ttyACM0,921600").kind == "serial"
    assert parse_url("serial:/dev/ttyUSB0,57600").host == "/dev/ttyUSB0,57600"
    with pytest.raises(LinkError, match="port 65536 out of range"):
        parse_url("tcp:127.0.0.1:65536")
    with pytest.raises(LinkError, match="expected e.g. udpout"):
        parse_url("")


def test_serial_errors(tmp_path):
    with pytest.raises(LinkError, match="cannot open /nonexistent/tty"):
        open_transport("serial:/nonexistent/tty,57600")
    with pytest.raises(LinkError, match="baud rate 'fast' is not a number"):
        open_transport("serial:/dev/null,fast")
    with pytest.raises(LinkError, match="not a serial port"):
        open_transport("serial:/dev/null,57600")


def test_bridge_over_a_serial_port(tmp_path):
    """A pseudo-terminal stands in for a USB autopilot: heartbeats out, a pose out after its heartbeat."""
    m = mavlink()
    master, slave = os.openpty()
    tty.setraw(master)
    os.set_blocking(master, False)
    try:
        with Bridge([f"{os.ttyname(slave)},115200"], flavor="ardupilot") as br:
            ap = new_mav(1, 1)
            os.write(master, bytes(m.MAVLink_heartbeat_message(2, 3, 0, 0, 3, 3).pack(ap)))
            assert br.wait_ready(3.0)
            e = Estimate(t_s=1.0, position_m=(1.0, 2.0, 3.0), velocity_m_s=(0.0, 0.0, 0.0),
                         covariance=np.eye(6) * 0.01, motion="hover", los=True, quality=0.9)
            assert br.publish(e).sent
            time.sleep(0.2)
            data = b""
            while True:
                try:
                    chunk = os.read(master, 65536)
                except BlockingIOError:
                    break
                if not chunk:
                    break
                data += chunk
    finally:
        os.close(master)
        os.close(slave)
    got = [x for x in new_mav(255, 0).parse_buffer(data) or [] if x.get_type() != "BAD_DATA"]
    types = [x.get_type() for x in got]
    assert "HEARTBEAT" in types
    vpe = next(x for x in got if x.get_type() == "VISION_POSITION_ESTIMATE")
    assert (vpe.x, vpe.y, vpe.z) == pytest.approx((2.0, 1.0, -3.0))


def test_tcp_client_reconnects_when_the_server_comes_back():
    from aim_mav.mavlink.transport import _TcpServer, parse_url as p

    srv = _TcpServer(p("tcpin:127.0.0.1:0"))
    port = srv.local_port()
    cli = open_transport(f"tcp:127.0.0.1:{port}", tcp_retry_s=0.05)
    assert cli.connected()
    srv.close()                                  # the SITL reboots: its port closes
    end = time.monotonic() + 2.0
    while cli.connected() and time.monotonic() < end:
        cli.recv(0.02)
    assert not cli.connected()
    srv = _TcpServer(p(f"tcpin:127.0.0.1:{port}"))
    end = time.monotonic() + 2.0
    while not cli.connected() and time.monotonic() < end:
        time.sleep(0.02)
    assert cli.connected() and cli.reconnects == 1
    assert cli.send(b"x")
    cli.close()
    srv.close()
