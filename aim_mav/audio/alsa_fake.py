"""Capture devices without hardware: ALSA ``file`` PCMs fed from recordings, through PortAudio.

Each fake array is an ALSA PCM (in a private config, never the user's ~/.asoundrc)::

    pcm.NAME {
      type plug
      slave {
        pcm { type file  slave.pcm { type null }  file "/dev/null"  infile "FIFO"  format "raw" }
        format S16_LE  channels N  rate 48000
      }
    }

PortAudio lists it like a card (``NAME``, ALSA host API) and captures from it through
its real ALSA path: each read of the capture stream reads the same number of frames from
``infile``. What we measured on alsa-lib 1.2.8 / PortAudio 19.6 (Debian 12):

* With a regular file as ``infile``, the ``null`` slave is not paced: capture runs about
  350x faster than real time, and after the end of the file the stream keeps delivering
  stale buffer contents (not silence).
* With a FIFO as ``infile`` the read blocks until data is written, so a writer thread
  (:class:`FifoFeeder`) paces the capture at real time, can pause it (a stalled device)
  and loop a recording (a soak). The file plugin issues one ``read()`` per period and does
  not retry short reads, so the feeder writes exactly one PortAudio block per ``write()``
  (``chunk_frames`` = the stream's ``blocksize``, ``dtype=int16``, ``latency='low'``);
  other combinations deliver stale frames in between.
* A PortAudio stream whose thread is blocked in that read cannot be stopped until the
  feeder writes again (``Pa_AbortStream`` joins the thread), which is why
  :class:`aim_mav.audio.live.ArrayCapture` closes streams with a bounded wait.

The config is picked up through ``XDG_CONFIG_HOME`` (alsa-lib reads
``$XDG_CONFIG_HOME/alsa/asoundrc`` after ``/etc/asound.conf`` and ``~/.asoundrc``); setting
``ALSA_CONFIG_PATH`` instead replaces alsa.conf and made PortAudio abort. Should an older
alsa-lib lack that hook, :func:`fake_alsa_arrays` falls back to ``$HOME/.asoundrc`` with
``HOME`` pointed at the private folder (for this process, until the context ends). PortAudio
enumerates devices once, so :func:`fake_alsa_arrays` re-initialises it
(:func:`aim_mav.audio.devices.rescan`) on entry and on exit.
"""

from __future__ import annotations

import array
import fcntl
import multiprocessing
import os
import termios
import threading
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np

__all__ = ["FakeArray", "FifoFeeder", "LiveReplay", "alsa_config", "fake_alsa_arrays", "replay_manifest_live", "to_int16_frames",
           "write_alsa_config"]

_F_SETPIPE_SZ = 1031  # fcntl.F_SETPIPE_SZ (Linux), absent from older Pythons' fcntl


@dataclass(frozen=True)
class FakeArray:
    """One fake capture device: ALSA PCM ``name`` with ``n_channels`` at ``sample_rate_hz``.

    By default the PCM is wrapped in ``plug`` (PortAudio may open it with any channel
    count, as it reports 128; the samples are those of the FIFO's ``n_channels``).
    ``exact_channels=True`` uses a ``multi`` PCM instead, which offers exactly
    ``n_channels`` (a device that really lacks channels, for the error paths).
    """

    name: str
    n_channels: int
    sample_rate_hz: int = 48000
    exact_channels: bool = False


def alsa_config(devices: Sequence[FakeArray], fifos: Sequence[Path]) -> str:
    """The asoundrc text defining every fake device over its FIFO."""
    parts = ["# written by aim_mav.audio.alsa_fake: fake capture arrays fed from FIFOs\n"]
    for d, f in zip(devices, fifos):
        if not d.name.replace("_", "").isalnum():
            raise ValueError(f"device name {d.name!r}: use letters, digits and _ only")
        if d.exact_channels:
            binds = " ".join(f"{c} {{ slave a channel {c} }}" for c in range(d.n_channels))
            parts.append(
                f"pcm.{d.name} {{\n"
                f"  type multi\n"
                f"  slaves.a {{ pcm {{ type file  slave.pcm {{ type null }}  file \"/dev/null\"  infile \"{f}\"  format \"raw\" }}"
                f"  channels {d.n_channels} }}\n"
                f"  bindings {{ {binds} }}\n"
                f"}}\n"
            )
            continue
        parts.append(
            f"pcm.{d.name} {{\n"
            f"  type plug\n"
            f"  slave {{\n"
            f"    pcm {{ type file  slave.pcm {{ type null }}  file \"/dev/null\"  infile \"{f}\"  format \"raw\" }}\n"
            f"    format S16_LE  channels {d.n_channels}  rate {d.sample_rate_hz}\n"
            f"  }}\n"
            f"  hint {{ show on  description \"aim-mav fake array ({d.n_channels} ch)\" }}\n"
            f"}}\n"
        )
    return "".join(parts)


def to_int16_frames(audio: np.ndarray) -> np.ndarray:
    """Channels-first full-scale float audio [shape=(n_channels, n)] -> int16 [shape=(n, n_channels)]."""
    x = np.asarray(audio)
    if x.dtype == np.int16:
        return np.ascontiguousarray(x.T)
    return np.ascontiguousarray(np.clip(np.round(x.T * 32768.0), -32768, 32767).astype(np.int16))


class FifoFeeder:
    """Writes int16 frames [shape=(n, n_channels)] into a FIFO at ``speed`` x real time.

    One ``write()`` per ``chunk_frames`` (set it to the capture's blocksize). ``loop``
    repeats the frames forever; otherwise silence follows them, so a capture stream stays
    stoppable. :meth:`pause` stops writing for a while (a device that stops delivering);
    :meth:`stop` ends the thread. ``frames_written`` counts frames handed to the pipe.

    ``max_queued_s``: like a real device, drop a chunk (counted in ``frames_dropped``)
    when more than this much audio is already waiting unread in the pipe (nobody is
    capturing); None (default) queues everything, up to the pipe's size, so that a test
    captures the recording from its first sample even if the stream opens late.
    """

    def __init__(self, fd: int, frames: np.ndarray, *, sample_rate_hz: int, chunk_frames: int = 480,
                 loop: bool = False, speed: float = 1.0, max_queued_s: float | None = None,
                 in_process: bool = False) -> None:
        if frames.ndim != 2 or frames.dtype != np.int16:
            raise ValueError(f"frames must be int16 [shape=(n, n_channels)], got {frames.dtype} {frames.shape}")
        self.fd = fd
        self.frames = np.ascontiguousarray(frames)
        self.rate = int(sample_rate_hz)
        self.chunk = int(chunk_frames)
        self.loop = loop
        self.speed = float(speed)
        self.frames_written = 0
        self.frames_dropped = 0
        self._max_queued_bytes = (
            None if max_queued_s is None else int(max_queued_s * self.rate) * frames.shape[1] * 2
        )
        self._silence = np.zeros((self.chunk, frames.shape[1]), np.int16).tobytes()
        self._resume_at = 0.0
        if in_process:
            # a child process (fork) instead of a thread: at many times real time the feeder's
            # Python loop would otherwise compete for the capturing process's GIL, which a
            # real array never does. pause() and the frame counters are thread-mode only.
            ctx = multiprocessing.get_context("fork")
            self._stop = ctx.Event()
            self._lock = ctx.Lock()
            self._thread = ctx.Process(target=self._run, name="aim-fifo-feeder", daemon=True)
        else:
            self._stop = threading.Event()
            self._lock = threading.Lock()
            self._thread = threading.Thread(target=self._run, name="aim-fifo-feeder", daemon=True)
        self.in_process = in_process

    def start(self) -> FifoFeeder:
        self._thread.start()
        return self

    def pause(self, seconds: float) -> None:
        """Write nothing for ``seconds`` from now (the reader blocks: a stalled device)."""
        if self.in_process:
            raise RuntimeError("FifoFeeder.pause needs the thread mode (in_process=False)")
        with self._lock:
            self._resume_at = time.monotonic() + seconds

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        if self.in_process and self._thread.is_alive():
            self._thread.kill()

    def _run(self) -> None:
        n = len(self.frames)
        pos = 0
        t0 = time.monotonic()
        sent = 0  # chunks paced since t0
        while not self._stop.is_set():
            with self._lock:
                resume = self._resume_at
            now = time.monotonic()
            if now < resume:
                self._stop.wait(resume - now)
                t0 = time.monotonic()  # real time restarts after the pause
                sent = 0
                continue
            if pos + self.chunk <= n:
                data = self.frames[pos : pos + self.chunk].tobytes()
                pos += self.chunk
            elif self.loop and n >= self.chunk:
                data = np.concatenate([self.frames[pos:], self.frames[: self.chunk - (n - pos)]]).tobytes()
                pos = self.chunk - (n - pos)
            else:
                data = self._silence
            if self._max_queued_bytes is not None and _queued_bytes(self.fd) > self._max_queued_bytes:
                self.frames_dropped += self.chunk
            else:
                try:
                    os.write(self.fd, data)
                except OSError:
                    return
                self.frames_written += self.chunk
            sent += 1
            due = t0 + sent * self.chunk / (self.rate * self.speed)
            delay = due - time.monotonic()
            if delay > 0:
                self._stop.wait(delay)


def _all_listed(devices: Sequence[FakeArray]) -> bool:
    from aim_mav.audio.devices import list_input_devices

    names = {d.name for d in list_input_devices()}
    return all(d.name in names for d in devices)


def _queued_bytes(fd: int) -> int:
    buf = array.array("i", [0])
    fcntl.ioctl(fd, termios.FIONREAD, buf, True)
    return int(buf[0])


def write_alsa_config(directory: str | os.PathLike[str], devices: Sequence[FakeArray]) -> Path:
    """(Re)write the private asoundrc under ``directory`` for ``devices`` (FIFOs
    ``directory/NAME.fifo``). Leaving a device out and calling
    :func:`aim_mav.audio.devices.rescan` is how a test unplugs it."""
    root = Path(directory)
    (root / "alsa").mkdir(parents=True, exist_ok=True)
    path = root / "alsa" / "asoundrc"
    path.write_text(alsa_config(devices, [root / f"{d.name}.fifo" for d in devices]), encoding="utf-8")
    return path


@contextmanager
def fake_alsa_arrays(directory: str | os.PathLike[str], devices: Sequence[FakeArray]) -> Iterator[dict[str, int]]:
    """Define ``devices`` in a private ALSA config under ``directory`` and make PortAudio see them.

    Yields ``{name: fifo_fd}``: the write end of each device's FIFO (opened read-write so
    that opening never blocks and the PCM's own open of the FIFO never blocks either).
    Feed each with a :class:`FifoFeeder`. On exit the FIFOs are closed, the environment
    restored and PortAudio re-initialised. Close every capture stream on these devices
    *before* leaving (while the feeders still write), or their threads stay blocked.
    """
    from aim_mav.audio.devices import rescan

    root = Path(directory)
    (root / "alsa").mkdir(parents=True, exist_ok=True)
    fifos = []
    fds: dict[str, int] = {}
    try:
        for d in devices:
            f = root / f"{d.name}.fifo"
            if f.exists():
                f.unlink()
            os.mkfifo(f)
            fd = os.open(f, os.O_RDWR)
            try:
                fcntl.fcntl(fd, _F_SETPIPE_SZ, 1 << 20)  # room for ~1 s of 8-ch int16 at 48 kHz
            except OSError:
                pass
            fds[d.name] = fd
            fifos.append(f)
        write_alsa_config(root, devices)
        saved = {k: os.environ.get(k) for k in ("XDG_CONFIG_HOME", "HOME")}
        os.environ["XDG_CONFIG_HOME"] = str(root)
        try:
            rescan()
            if not _all_listed(devices):
                # alsa-lib older than the $XDG_CONFIG_HOME/alsa/asoundrc hook: ~/.asoundrc,
                # with HOME pointed here for this process only.
                (root / ".asoundrc").write_text((root / "alsa" / "asoundrc").read_text(), encoding="utf-8")
                os.environ["HOME"] = str(root)
                rescan()
                if not _all_listed(devices):
                    from aim_mav.audio.devices import DeviceError

                    raise DeviceError(f"ALSA did not pick up the fake devices defined in {root / 'alsa' / 'asoundrc'}")
            yield fds
        finally:
            # EOF first: a stream thread still blocked in a read returns, so that
            # PortAudio's terminate (in rescan) cannot hang on it.
            for fd in fds.values():
                try:
                    os.close(fd)
                except OSError:
                    pass
            fds.clear()
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v
            rescan()
    finally:
        for fd in fds.values():
            try:
                os.close(fd)
            except OSError:
                pass
        for f in fifos:
            try:
                f.unlink()
            except OSError:
                pass


@dataclass(frozen=True, eq=False)
class LiveReplay:
    """A recording playing on fake capture devices, and the site that names them.

    ``site`` is the manifest's arrays with ``device`` set to their fake devices (pass it
    to :class:`aim_mav.audio.live.SiteCapture`); ``feeders`` by array id. Captured frames
    are device full scale; multiply by ``units_per_full_scale`` to get the recording's
    units back (``units``: ``"pascal"`` or ``"full_scale"``), e.g. for the front end.
    Call :meth:`start` once the capture is open: the feeders then write in step.
    """

    site: object  # aim_mav.config.Site
    feeders: dict
    units: str
    units_per_full_scale: float
    duration_s: float

    def start(self) -> None:
        for f in self.feeders.values():
            f.start()

    def stop(self) -> None:
        for f in self.feeders.values():
            f.stop()


@contextmanager
def replay_manifest_live(
    manifest_path: str | os.PathLike[str],
    directory: str | os.PathLike[str],
    *,
    speed: float = 1.0,
    loop: bool = False,
    chunk_frames: int = 480,
    peak_full_scale: float = 0.5,
    max_queued_s: float | None = None,
    feeders_in_process: bool = False,
) -> Iterator[LiveReplay]:
    """Play a recording (manifest + WAVs) on one fake ALSA array per manifest array.

    Each array's WAV channels are written to a device named ``aimfake_<id>`` with the
    geometry's ``device_channels`` (the manifest's channel map places the microphones, so
    the site's channel map reads them back), int16, one scale for all arrays
    (``peak_full_scale`` at the loudest sample), at ``speed`` x real time; after the end
    the devices deliver silence (or the recording again with ``loop``). ``chunk_frames``
    must equal the capture's ``blocksize_frames``; ``max_queued_s`` and ``feeders_in_process``
    (``in_process``) as in :class:`FifoFeeder`.
    """
    from dataclasses import replace

    from aim_mav.audio.recording import open_recording, read_wav
    from aim_mav.config import Site

    rec = open_recording(manifest_path)
    m = rec.manifest
    audio = {}
    peak = 0.0
    for a in m.arrays:
        _, x = read_wav(a.wav_path, units=m.units)
        x = x[:, : rec.n_samples]
        n_dev = max(a.placement.geometry.device_channels, max(a.placement.channels) + 1, x.shape[0])
        dev = np.zeros((n_dev, x.shape[1]))
        dev[: x.shape[0]] = x
        audio[a.id] = dev
        peak = max(peak, float(np.max(np.abs(x))) if x.size else 0.0)
    scale = peak_full_scale / peak if peak > 0 else 1.0
    names = {a.id: "aimfake_" + "".join(ch if ch.isalnum() else "_" for ch in a.id) for a in m.arrays}
    fakes = [FakeArray(names[a.id], audio[a.id].shape[0], m.sample_rate_hz) for a in m.arrays]
    with fake_alsa_arrays(directory, fakes) as fds:
        feeders = {
            a.id: FifoFeeder(fds[names[a.id]], to_int16_frames(audio[a.id] * scale), sample_rate_hz=m.sample_rate_hz,
                             chunk_frames=chunk_frames, loop=loop, speed=speed, max_queued_s=max_queued_s,
                             in_process=feeders_in_process)
            for a in m.arrays
        }
        site = Site(
            name=m.path.parent.name or "replay",
            arrays=tuple(replace(a.placement, device=names[a.id]) for a in m.arrays),
            temperature_c=m.temperature_c if m.temperature_c is not None else 20.0,
            origin=m.origin,
            source=str(m.path),
        )
        replay = LiveReplay(site, feeders, m.units, 1.0 / scale, rec.duration_s)
        try:
            yield replay
        finally:
            for f in feeders.values():
                if f._thread.is_alive():
                    f.stop()
