"""Capture devices through PortAudio (sounddevice): list, recognise, resolve, check.

Known arrays are recognised by the name the driver gives the card and by the number of
input channels it offers (DESIGN.md, "Geometries"):

=====================  ==========================================  ========  ===========
geometry               PortAudio / ALSA name contains               channels  mics on
=====================  ==========================================  ========  ===========
``respeaker_6mic``     ``seeed-8mic-voicecard`` (AC108 x2)          8         0-5
``respeaker_4mic``     ``seeed-4mic-voicecard`` (AC108)             4         0-3
``respeaker_usb_v2``   ``ReSpeaker 4 Mic Array (UAC1.0)``           6         1-4
=====================  ==========================================  ========  ===========

The USB array delivers 6 channels only with Seeed's ``6_channels_firmware.bin``; with
the default 1-channel firmware it is recognised and reported as unusable.

sounddevice is imported inside the functions, never at import time: ``aim-mav --help``
and the recording paths must work on a machine without PortAudio.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any

from aim_mav.errors import AimError, AudioFormatError

__all__ = [
    "DeviceError",
    "InputDevice",
    "KnownArray",
    "KNOWN_ARRAYS",
    "import_sounddevice",
    "list_input_devices",
    "recognise",
    "resolve_device",
    "check_capture",
    "rescan",
]


class DeviceError(AimError):
    """A capture device is missing, ambiguous, cannot be opened, or PortAudio is absent."""


@dataclass(frozen=True)
class InputDevice:
    """One PortAudio device that can capture."""

    index: int
    name: str
    hostapi: str
    max_input_channels: int
    default_samplerate_hz: float

    @property
    def stable_name(self) -> str:
        """The part of the name that survives re-plugging: no ``(hw:N,M)`` card index."""
        return re.sub(r"\s*\(hw:\d+,\d+\)\s*$", "", self.name).strip()


@dataclass(frozen=True)
class KnownArray:
    """A microphone array we can recognise: its geometry name and its device signature."""

    geometry: str
    label: str
    name_pattern: str          # regex over the name, lower-cased, non-alphanumerics removed
    device_channels: int
    mic_channels: tuple[int, ...]
    note: str = ""


KNOWN_ARRAYS: tuple[KnownArray, ...] = (
    KnownArray("respeaker_6mic", "ReSpeaker 6-Mic Circular Array HAT", r"seeed8mic", 8, (0, 1, 2, 3, 4, 5),
               "channels 6 and 7 are the playback loop-back"),
    KnownArray("respeaker_4mic", "ReSpeaker 4-Mic Array HAT", r"seeed4mic", 4, (0, 1, 2, 3)),
    KnownArray("respeaker_usb_v2", "ReSpeaker USB Mic Array v2.0", r"respeaker(?!.*seeed)", 6, (1, 2, 3, 4),
               "needs the 6-channel 48 kHz firmware (6_channels_firmware.bin), AGC off"),
)


def import_sounddevice() -> Any:
    """sounddevice, or a :class:`DeviceError` that says how to get PortAudio."""
    try:
        import sounddevice
    except ImportError as err:
        raise DeviceError("live capture needs sounddevice: pip install 'aim-mav[live]'") from err
    except OSError as err:  # sounddevice raises OSError when libportaudio is missing
        raise DeviceError(
            f"PortAudio library not found ({err}); on Debian/Raspberry Pi OS: apt-get install libportaudio2"
        ) from err
    return sounddevice


def _normalise(name: str) -> str:
    return re.sub(r"[^a-z0-9]", "", name.lower())


def list_input_devices() -> list[InputDevice]:
    """Every device with at least one input channel, as PortAudio enumerated it."""
    sd = import_sounddevice()
    hostapis = sd.query_hostapis()
    out = []
    for d in sd.query_devices():
        if int(d["max_input_channels"]) < 1:
            continue
        out.append(
            InputDevice(
                index=int(d["index"]),
                name=str(d["name"]),
                hostapi=str(hostapis[d["hostapi"]]["name"]),
                max_input_channels=int(d["max_input_channels"]),
                default_samplerate_hz=float(d["default_samplerate"]),
            )
        )
    return out


def recognise(device: InputDevice) -> KnownArray | None:
    """The known array this device is, by name, or None. Channel counts are not required
    to match here (a USB array on 1-channel firmware is still recognised, so that
    ``aim-mav devices`` can say what is wrong with it)."""
    norm = _normalise(device.name)
    for k in KNOWN_ARRAYS:
        if re.search(k.name_pattern, norm):
            return k
    return None


def resolve_device(spec: str | int | None, *, geometry: str | None = None, what: str = "device") -> InputDevice:
    """Find the input device a site file names.

    ``spec`` is a PortAudio index (``3`` or ``"3"``), or a case-insensitive fragment of
    the name (``"seeed-8mic"``, ``"ReSpeaker 4 Mic"``); an exact name wins over fragments.
    With ``spec=None`` the one connected device recognised as ``geometry`` is taken.
    Missing or ambiguous devices raise :class:`DeviceError` listing what is there.
    """
    devices = list_input_devices()
    listing = "; ".join(f"[{d.index}] {d.name} ({d.max_input_channels} in)" for d in devices) or "none"
    hint = f" (input devices: {listing}; see 'aim-mav devices')"
    if spec is None:
        if geometry is None:
            raise DeviceError(f"{what}: no device given and no geometry to recognise one by")
        known = [d for d in devices if (k := recognise(d)) is not None and k.geometry == geometry]
        # a recognised device that cannot deliver the array's channels (a USB array on
        # its 1-channel firmware) is not a candidate
        found = [d for d in known if d.max_input_channels >= recognise(d).device_channels]
        if len(found) == 1:
            return found[0]
        if not found:
            extra = "".join(f"; '{d.name}' offers only {d.max_input_channels} channel(s){_firmware_hint(d)}" for d in known)
            raise DeviceError(
                f"{what}: no connected device is recognised as {geometry}{extra}; set 'device:' in the site file{hint}"
            )
        raise DeviceError(
            f"{what}: {len(found)} devices are recognised as {geometry} "
            f"({', '.join(repr(d.name) for d in found)}); set 'device:' to tell them apart"
        )
    text = str(spec).strip()
    if re.fullmatch(r"\d+", text):
        idx = int(text)
        for d in devices:
            if d.index == idx:
                return d
        raise DeviceError(f"{what}: no input device with index {idx}{hint}")
    exact = [d for d in devices if d.name.lower() == text.lower() or d.stable_name.lower() == text.lower()]
    if len(exact) == 1:
        return exact[0]
    frag = [d for d in devices if text.lower() in d.name.lower()]
    if len(frag) == 1:
        return frag[0]
    if not frag:
        raise DeviceError(f"{what}: no input device named like '{text}'{hint}")
    raise DeviceError(
        f"{what}: '{text}' matches {len(frag)} input devices "
        f"({', '.join(f'[{d.index}] {d.name}' for d in frag)}); use a longer name or an index"
    )


def check_capture(
    device: InputDevice,
    *,
    channels: int,
    sample_rate_hz: float,
    dtype: str = "int16",
    what: str = "device",
) -> None:
    """PortAudio's own answer (``sounddevice.check_input_settings``) to "can it capture
    ``channels`` at ``sample_rate_hz``?"; an :class:`AudioFormatError` naming what the
    device offers when it cannot."""
    sd = import_sounddevice()
    if channels > device.max_input_channels:
        raise AudioFormatError(
            f"{what}: '{device.name}' offers {device.max_input_channels} input channel"
            f"{'s' if device.max_input_channels != 1 else ''}; {channels} needed"
            + _firmware_hint(device)
        )
    try:
        sd.check_input_settings(device=device.index, channels=channels, samplerate=sample_rate_hz, dtype=dtype)
    except sd.PortAudioError as err:
        raise AudioFormatError(
            f"{what}: '{device.name}' cannot capture {channels} channels at {sample_rate_hz:g} Hz "
            f"({dtype}): {err} (its default rate is {device.default_samplerate_hz:g} Hz)"
        ) from err
    except ValueError as err:
        raise AudioFormatError(f"{what}: '{device.name}': {err}") from err


def _firmware_hint(device: InputDevice) -> str:
    k = recognise(device)
    if k is not None and k.geometry == "respeaker_usb_v2" and device.max_input_channels < k.device_channels:
        return f" ({k.label}: {k.note})"
    return ""


def rescan() -> None:
    """Re-initialise PortAudio so that devices plugged in (or configured) since are listed.

    PortAudio enumerates devices once, at initialisation; this closes every open stream
    of the process. sounddevice has no public call for it, so its module functions
    ``_terminate``/``_initialize`` are used (present in sounddevice 0.4 and 0.5).
    """
    sd = import_sounddevice()
    term = getattr(sd, "_terminate", None)
    init = getattr(sd, "_initialize", None)
    if term is None or init is None:
        raise DeviceError(f"sounddevice {sd.__version__} cannot re-enumerate devices (no _terminate/_initialize)")
    term()
    init()
