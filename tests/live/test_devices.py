"""Device listing, recognition and the bad-device errors, through PortAudio's enumeration."""

from __future__ import annotations

import textwrap

import pytest

from aim_mav.audio.devices import DeviceError, check_capture, list_input_devices, recognise, resolve_device
from aim_mav.audio.live import ArrayCapture, SiteCapture
from aim_mav.cli import main
from aim_mav.errors import AudioFormatError
from tests.live.harness import placement


def by_name(name):
    return next(d for d in list_input_devices() if d.name == name)


def test_fake_arrays_are_listed_and_recognised(fake_arrays):
    names = {d.name for d in list_input_devices()}
    assert {"aimtest_seeed8mic", "aimtest_respeaker_usb", "aimtest2_seeed8mic", "aimtest_2ch"} <= names
    assert recognise(by_name("aimtest_seeed8mic")).geometry == "respeaker_6mic"
    assert recognise(by_name("aimtest_respeaker_usb")).geometry == "respeaker_usb_v2"
    assert recognise(by_name("aimtest_2ch")) is None
    assert by_name("aimtest_2ch").max_input_channels == 2


def test_resolve_by_fragment_index_and_geometry(fake_arrays):
    usb = resolve_device("respeaker_USB")
    assert usb.name == "aimtest_respeaker_usb"
    assert resolve_device(str(usb.index)).name == usb.name
    # the 1-channel-firmware USB array is recognised but not a candidate
    assert recognise(by_name("aimtest_respeaker_fw1")).geometry == "respeaker_usb_v2"
    assert resolve_device(None, geometry="respeaker_usb_v2").name == usb.name
    assert resolve_device("aimtest_seeed8mic").name == "aimtest_seeed8mic"  # exact beats fragment of aimtest2_...


def test_missing_and_ambiguous_devices(fake_arrays):
    with pytest.raises(DeviceError, match=r"no input device named like 'nosuch'.*aimtest_seeed8mic"):
        resolve_device("nosuch")
    with pytest.raises(DeviceError, match=r"no input device with index 999"):
        resolve_device(999)
    with pytest.raises(DeviceError, match=r"'seeed8mic' matches 2 input devices"):
        resolve_device("seeed8mic")
    with pytest.raises(DeviceError, match=r"2 devices are recognised as respeaker_6mic"):
        resolve_device(None, geometry="respeaker_6mic")
    with pytest.raises(DeviceError, match=r"no connected device is recognised as respeaker_4mic"):
        resolve_device(None, geometry="respeaker_4mic")
    with pytest.raises(AudioFormatError, match=r"'aimtest_respeaker_fw1' offers 1 input channel; 5 needed.*6_channels_firmware"):
        ArrayCapture(placement("aimtest_respeaker_fw1", "respeaker_usb_v2"))
    with pytest.raises(DeviceError, match=r"array a1: no input device named like 'gone'"):
        ArrayCapture(placement("gone"))


def test_device_lacking_channels_or_rate(fake_arrays):
    with pytest.raises(AudioFormatError, match=r"array a1: 'aimtest_2ch' offers 2 input channels; 6 needed"):
        ArrayCapture(placement("aimtest_2ch"))
    dev = by_name("aimtest_2ch")
    check_capture(dev, channels=2, sample_rate_hz=48000)  # what it can do passes
    with pytest.raises(AudioFormatError, match=r"'aimtest_2ch' cannot capture 2 channels at 768000 Hz.*Invalid sample rate"):
        check_capture(dev, channels=2, sample_rate_hz=768000)
    with pytest.raises(AudioFormatError, match=r"sample_rate_hz=1000 must be an integer in 8000..384000"):
        ArrayCapture(placement("aimtest_seeed8mic"), sample_rate_hz=1000)
    with pytest.raises(AudioFormatError, match=r"ring_s=0.05 s is too short"):
        ArrayCapture(placement("aimtest_seeed8mic"), ring_s=0.05)
    with pytest.raises(AudioFormatError, match=r"stall_timeout_s=0 must be a positive"):
        ArrayCapture(placement("aimtest_seeed8mic"), stall_timeout_s=0)


def test_two_arrays_cannot_share_a_device(fake_arrays):
    arrays = [placement("aimtest_seeed8mic", array_id="a1"), placement("aimtest_seeed8mic", array_id="a2")]
    with pytest.raises(DeviceError, match=r"arrays a1 and a2 both name device 'aimtest_seeed8mic'"):
        SiteCapture(arrays)


def test_devices_verb_lists_and_suggests_site_entries(fake_arrays, capsys):
    assert main(["devices"]) == 0
    out = capsys.readouterr().out
    assert "aimtest_seeed8mic" in out and "aimtest_2ch" in out
    assert "ReSpeaker 6-Mic Circular Array HAT: geometry respeaker_6mic, 8 ch at 48000 Hz OK" in out
    assert "ReSpeaker USB Mic Array v2.0: geometry respeaker_usb_v2, 6 ch at 48000 Hz OK, mics on channels [1, 2, 3, 4]" in out
    assert 'device: "aimtest_respeaker_usb"' in out and "channels: [0, 1, 2, 3, 4, 5]" in out
    assert ("[{}] aimtest_respeaker_fw1".format(by_name("aimtest_respeaker_fw1").index) in out
            and "ReSpeaker USB Mic Array v2.0 (respeaker_usb_v2) but NOT usable" in out
            and "offers 1 input channel; 6 needed (ReSpeaker USB Mic Array v2.0: needs the 6-channel 48 kHz firmware" in out)
    assert 'device: "aimtest_respeaker_fw1"' not in out
    assert main(["devices", "--rate", "768000"]) == 0
    assert "NOT usable" in capsys.readouterr().out


def write_site(tmp_path, device: str) -> str:
    p = tmp_path / "site.yaml"
    p.write_text(textwrap.dedent(f"""\
        name: t
        arrays:
          - {{id: a1, geometry: respeaker_6mic, device: "{device}", position_m: [0, 0, 1]}}
          - {{id: a2, geometry: respeaker_usb_v2, device: "aimtest_respeaker_usb", position_m: [4, 0, 1]}}
        """))
    return str(p)


def test_devices_verb_checks_a_site_file(fake_arrays, tmp_path, capsys):
    assert main(["devices", "--site", write_site(tmp_path, "aimtest_seeed8mic")]) == 0
    out = capsys.readouterr().out
    assert "a1: [" in out and "aimtest_seeed8mic: 8 ch at 48000 Hz OK" in out
    assert "a2: [" in out and "aimtest_respeaker_usb: 6 ch at 48000 Hz OK, mics on channels [1, 2, 3, 4]" in out
    # a site that names a device that is not there: one line, exit status 2
    assert main(["devices", "--site", write_site(tmp_path, "seeed-8mic-voicecard")]) == 2
    err = capsys.readouterr().err
    assert "DeviceError" in err and "array a1: no input device named like 'seeed-8mic-voicecard'" in err
    assert len(err.strip().splitlines()) == 1
    assert main(["devices", "--site", write_site(tmp_path, "aimtest_2ch")]) == 2
    assert "AudioFormatError" in capsys.readouterr().err
    # the shipped example names real hardware, absent here
    assert main(["devices", "--site", "example_live"]) == 2
    assert "no input device named like 'seeed-8mic-voicecard'" in capsys.readouterr().err


def test_missing_sounddevice_is_a_clear_error(monkeypatch, capsys):
    """Without sounddevice (or PortAudio) the verb says what to install; exit status 2."""
    import sys

    monkeypatch.setitem(sys.modules, "sounddevice", None)  # makes `import sounddevice` fail
    with pytest.raises(DeviceError, match=r"live capture needs sounddevice: pip install 'aim-mav\[live\]'"):
        list_input_devices()
    assert main(["devices"]) == 2
    assert "needs sounddevice" in capsys.readouterr().err
