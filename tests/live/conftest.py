"""Fake capture arrays through the real PortAudio/ALSA path (aim_mav.audio.alsa_fake).

Skipped, with the reason, only when PortAudio itself (libportaudio2) or sounddevice is
missing; CI installs libportaudio2 and alsa-utils, so there these tests run.
"""

from __future__ import annotations

import pytest

from aim_mav.audio.alsa_fake import fake_alsa_arrays
from tests.live.harness import DEVICES


def _portaudio():
    try:
        import sounddevice
    except ImportError as err:
        pytest.skip(f"sounddevice not installed ({err}); pip install 'aim-mav[live]'")
    except OSError as err:
        pytest.skip(f"PortAudio library (libportaudio2) not found: {err}")
    return sounddevice


@pytest.fixture(scope="session")
def portaudio():
    """sounddevice with PortAudio's ALSA host API, or skip saying what is missing."""
    sd = _portaudio()
    if not any(h["name"] == "ALSA" for h in sd.query_hostapis()):
        pytest.skip("PortAudio was built without ALSA")
    return sd


@pytest.fixture(scope="module")
def fake_arrays(portaudio, tmp_path_factory):
    """{device name: FIFO fd} for DEVICES, visible to PortAudio for this module."""
    with fake_alsa_arrays(tmp_path_factory.mktemp("alsa"), DEVICES) as fds:
        yield fds


