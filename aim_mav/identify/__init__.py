"""Drone identification: MFCC sequences -> LSTM (ONNX, onnxruntime) -> profile name.

``Identifier.load()`` gives the shipped model; ``identify(audio_mono, sample_rate_hz)``
an :class:`Identification` ("unknown" when no profile matches well); :class:`IdentityVote`
a stable answer over a stream; :func:`identify_drone` the profile to load when a manifest
names no drone. Training: ``tools/train_identifier.py`` (torch, CPU).
"""

from aim_mav.identify.features import FeatureSpec, clip_features
from aim_mav.identify.identifier import (
    UNKNOWN,
    Identification,
    Identifier,
    ModelError,
    metadata_path_for,
    shipped_model_path,
)
from aim_mav.identify.profiles import identify_drone, profile_for
from aim_mav.identify.vote import IdentityVote, VoteResult

__all__ = [
    "UNKNOWN",
    "FeatureSpec",
    "Identification",
    "Identifier",
    "IdentityVote",
    "ModelError",
    "VoteResult",
    "clip_features",
    "identify_drone",
    "profile_for",
    "metadata_path_for",
    "shipped_model_path",
]
