"""Byte transports named by pymavlink connection strings.

``udpout:HOST:PORT`` (send to a fixed address, hear replies), ``udpin:HOST:PORT`` / ``udp:``
(bind; reply to whoever spoke last), ``tcp:HOST:PORT`` (client; reconnects on close, as after
an ArduPilot SITL reboot), ``tcpin:HOST:PORT`` (server; every accepted client), and serial
ports ``/dev/ttyACM0[,BAUD]`` (``serial:`` prefix optional; raw 8N1 through termios).

All are implemented here rather than through pymavlink's ``mavutil``, so that reconnection,
timeouts and errors are under our control and ``mavutil``'s process-wide globals (it writes
``MAVLINK20``/``MAVLINK_DIALECT`` into ``os.environ``) stay out of the way (CONVENTIONS.md). Nothing here blocks longer than the ``timeout_s`` it is given.
"""

from __future__ import annotations

import select
import socket
import time
from dataclasses import dataclass

from aim_mav.errors import LinkError

__all__ = ["Transport", "parse_url", "open_transport", "Endpoint"]


@dataclass(frozen=True)
class Endpoint:
    kind: str   # udpout | udpin | tcp | tcpin | serial
    host: str
    port: int
    url: str


def parse_url(url: str) -> Endpoint:
    """Parse a pymavlink-style connection string; raise LinkError naming what is wrong."""
    if not isinstance(url, str) or not url:
        raise LinkError(f"connection string {url!r}: expected e.g. udpout:127.0.0.1:14550, tcp:127.0.0.1:5760")
    head, _, rest = url.partition(":")
    kind = {"udp": "udpin", "udpin": "udpin", "udpout": "udpout", "tcp": "tcp", "tcpin": "tcpin"}.get(head)
    if kind is None:
        if url.startswith(("/dev/", "COM", "serial:")) or head in ("serial",):
            return Endpoint("serial", url.removeprefix("serial:"), 0, url)
        raise LinkError(
            f"connection string {url!r}: unknown scheme {head!r} "
            "(expected udpin:, udpout:, udp:, tcp:, tcpin: or a serial device such as /dev/ttyACM0,115200)"
        )
    host, _, port_s = rest.rpartition(":")
    try:
        port = int(port_s)
    except ValueError as err:
        raise LinkError(f"connection string {url!r}: port {port_s!r} is not a number") from err
    if not 0 <= port <= 65535:
        raise LinkError(f"connection string {url!r}: port {port} out of range 0..65535")
    return Endpoint(kind, host or "0.0.0.0", port, url)


class Transport:
    """Datagram/stream of bytes to one peer (or several, for servers)."""

    def __init__(self, ep: Endpoint) -> None:
        self.endpoint = ep
        self.reconnects = 0

    @property
    def url(self) -> str:
        return self.endpoint.url

    def connected(self) -> bool:  # pragma: no cover - overridden
        return True

    def send(self, data: bytes) -> bool:  # pragma: no cover - overridden
        raise NotImplementedError

    def recv(self, timeout_s: float) -> list[bytes]:  # pragma: no cover - overridden
        raise NotImplementedError

    def close(self) -> None:  # pragma: no cover - overridden
        pass

    def fileno_list(self) -> list[socket.socket]:
        return []


class _Udp(Transport):
    def __init__(self, ep: Endpoint) -> None:
        super().__init__(ep)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        self.peer: tuple[str, int] | None = None
        try:
            if ep.kind == "udpin":
                self.sock.bind((ep.host, ep.port))
            else:
                self.peer = (ep.host, ep.port)
                self.sock.bind(("0.0.0.0", 0))
        except OSError as err:
            self.sock.close()
            raise LinkError(f"{ep.url}: cannot bind UDP socket: {err.strerror}") from err
        self.sock.setblocking(False)

    def local_port(self) -> int:
        return self.sock.getsockname()[1]

    def connected(self) -> bool:
        return self.peer is not None

    def send(self, data: bytes) -> bool:
        if self.peer is None:
            return False
        try:
            self.sock.sendto(data, self.peer)
            return True
        except OSError:
            return False  # ICMP unreachable, full buffer...: a lost datagram, like on the air

    def recv(self, timeout_s: float) -> list[bytes]:
        out: list[bytes] = []
        try:
            r, _, _ = select.select([self.sock], [], [], max(0.0, timeout_s))
        except (OSError, ValueError):
            return out
        if not r:
            return out
        for _ in range(256):
            try:
                data, addr = self.sock.recvfrom(65535)
            except BlockingIOError:
                break
            except OSError:
                break
            if self.endpoint.kind == "udpin":
                self.peer = addr
            out.append(data)
        return out

    def close(self) -> None:
        self.sock.close()


class _TcpClient(Transport):
    """TCP client that reconnects (every ``retry_s``) after a close, refusal or error."""

    def __init__(self, ep: Endpoint, retry_s: float = 0.2) -> None:
        super().__init__(ep)
        self.retry_s = retry_s
        self.sock: socket.socket | None = None
        self._next_try = 0.0
        self._ever_connected = False
        self._try_connect()

    def _try_connect(self) -> None:
        now = time.monotonic()
        if self.sock is not None or now < self._next_try:
            return
        self._next_try = now + self.retry_s
        s = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        s.settimeout(min(0.5, self.retry_s * 2))
        try:
            s.connect((self.endpoint.host, self.endpoint.port))
        except OSError:
            s.close()
            return
        s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        s.setblocking(False)
        self.sock = s
        if self._ever_connected:
            self.reconnects += 1
        self._ever_connected = True

    def _drop(self) -> None:
        if self.sock is not None:
            self.sock.close()
            self.sock = None

    def connected(self) -> bool:
        self._try_connect()
        return self.sock is not None

    def send(self, data: bytes) -> bool:
        if not self.connected():
            return False
        assert self.sock is not None
        try:
            self.sock.sendall(data)
            return True
        except BlockingIOError:
            return False
        except OSError:
            self._drop()
            return False

    def recv(self, timeout_s: float) -> list[bytes]:
        if not self.connected():
            time.sleep(min(timeout_s, self.retry_s))
            return []
        assert self.sock is not None
        try:
            r, _, _ = select.select([self.sock], [], [], max(0.0, timeout_s))
        except (OSError, ValueError):
            self._drop()
            return []
        if not r:
            return []
        try:
            data = self.sock.recv(65536)
        except BlockingIOError:
            return []
        except OSError:
            self._drop()
            return []
        if not data:  # orderly close by the peer (SITL reboot)
            self._drop()
            return []
        return [data]

    def close(self) -> None:
        self._drop()
        self._next_try = float("inf")


class _TcpServer(Transport):
    """TCP server: accepts any number of clients; sends to all of them."""

    def __init__(self, ep: Endpoint) -> None:
        super().__init__(ep)
        self.listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self.listener.bind((ep.host, ep.port))
        except OSError as err:
            self.listener.close()
            raise LinkError(f"{ep.url}: cannot listen: {err.strerror}") from err
        self.listener.listen(4)
        self.listener.setblocking(False)
        self.clients: list[socket.socket] = []
        self._accepted = 0

    def local_port(self) -> int:
        return self.listener.getsockname()[1]

    def _accept(self) -> None:
        while True:
            try:
                c, _ = self.listener.accept()
            except (BlockingIOError, OSError):
                return
            c.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            c.setblocking(False)
            self.clients.append(c)
            self._accepted += 1
            if self._accepted > 1:
                self.reconnects += 1

    def connected(self) -> bool:
        self._accept()
        return bool(self.clients)

    def send(self, data: bytes) -> bool:
        self._accept()
        ok = False
        for c in list(self.clients):
            try:
                c.sendall(data)
                ok = True
            except BlockingIOError:
                pass
            except OSError:
                self._remove(c)
        return ok

    def _remove(self, c: socket.socket) -> None:
        c.close()
        if c in self.clients:
            self.clients.remove(c)

    def drop_clients(self) -> None:
        for c in list(self.clients):
            self._remove(c)

    def recv(self, timeout_s: float) -> list[bytes]:
        try:
            r, _, _ = select.select([self.listener, *self.clients], [], [], max(0.0, timeout_s))
        except (OSError, ValueError):
            return []
        out = []
        for s in r:
            if s is self.listener:
                self._accept()
                continue
            try:
                data = s.recv(65536)
            except BlockingIOError:
                continue
            except OSError:
                self._remove(s)
                continue
            if not data:
                self._remove(s)
            else:
                out.append(data)
        return out

    def close(self) -> None:
        self.drop_clients()
        self.listener.close()


class _Serial(Transport):
    """A serial port (``/dev/ttyACM0,115200``; ``serial:`` prefix optional), raw 8N1 via termios.

    No pyserial needed. If the device vanishes (USB unplugged, autopilot rebooting) it is
    re-opened every ``retry_s``.
    """

    def __init__(self, ep: Endpoint, retry_s: float = 0.5) -> None:
        super().__init__(ep)
        dev, _, baud_s = ep.host.partition(",")
        self.device = dev
        try:
            self.baud = int(baud_s) if baud_s else 115200
        except ValueError as err:
            raise LinkError(f"{ep.url}: baud rate {baud_s!r} is not a number") from err
        import termios

        if not hasattr(termios, f"B{self.baud}"):
            raise LinkError(f"{ep.url}: baud rate {self.baud} not supported by this system")
        self.retry_s = retry_s
        self.fd: int | None = None
        self._next_try = 0.0
        self._opened = 0
        self._open(raise_errors=True)

    def _open(self, *, raise_errors: bool = False) -> None:
        import os
        import termios
        import tty

        now = time.monotonic()
        if self.fd is not None or now < self._next_try:
            return
        self._next_try = now + self.retry_s
        try:
            fd = os.open(self.device, os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK)
        except OSError as err:
            if raise_errors:
                raise LinkError(f"{self.endpoint.url}: cannot open {self.device}: {err.strerror}") from err
            return
        try:
            tty.setraw(fd)
            attrs = termios.tcgetattr(fd)
            speed = getattr(termios, f"B{self.baud}")
            attrs[4] = attrs[5] = speed
            termios.tcsetattr(fd, termios.TCSANOW, attrs)
        except termios.error as err:
            os.close(fd)
            if raise_errors:
                raise LinkError(f"{self.endpoint.url}: {self.device} is not a serial port ({err})") from err
            return
        self.fd = fd
        self._opened += 1
        if self._opened > 1:
            self.reconnects += 1

    def _drop(self) -> None:
        import os

        if self.fd is not None:
            os.close(self.fd)
            self.fd = None

    def connected(self) -> bool:
        self._open()
        return self.fd is not None

    def send(self, data: bytes) -> bool:
        import os

        if not self.connected():
            return False
        assert self.fd is not None
        try:
            view = memoryview(data)
            while view:
                n = os.write(self.fd, view)
                view = view[n:]
            return True
        except BlockingIOError:
            return False
        except OSError:
            self._drop()
            return False

    def recv(self, timeout_s: float) -> list[bytes]:
        import os

        if not self.connected():
            time.sleep(min(timeout_s, self.retry_s))
            return []
        assert self.fd is not None
        try:
            r, _, _ = select.select([self.fd], [], [], max(0.0, timeout_s))
            if not r:
                return []
            data = os.read(self.fd, 4096)
        except BlockingIOError:
            return []
        except OSError:
            self._drop()
            return []
        return [data] if data else []

    def close(self) -> None:
        self._drop()
        self._next_try = float("inf")


def open_transport(url: str, *, tcp_retry_s: float = 0.2) -> Transport:
    """Open the transport a connection string names (LinkError on failure)."""
    ep = parse_url(url)
    if ep.kind in ("udpin", "udpout"):
        return _Udp(ep)
    if ep.kind == "tcp":
        return _TcpClient(ep, retry_s=tcp_retry_s)
    if ep.kind == "tcpin":
        return _TcpServer(ep)
    return _Serial(ep)


