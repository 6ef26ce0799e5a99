"""Audio sources: recordings on disk (manifest + WAVs) and, with [live], capture devices."""

from aim_mav.audio.recording import Recording, open_recording, read_wav, write_wav

__all__ = ["Recording", "open_recording", "read_wav", "write_wav"]
