"""From an identification to the drone profile the tracker loads (paper Sec. 4.2)."""

from __future__ import annotations

import numpy as np

from aim_mav.config import DroneProfile, load_drone
from aim_mav.identify.identifier import Identification, Identifier

__all__ = ["profile_for", "identify_drone"]


def profile_for(identification: Identification) -> DroneProfile | None:
    """The params/drones profile named by ``identification``, or None when it is unknown.

    A model trained on the user's own classes may name a class with no profile file: that
    is a ConfigError naming the class and the known profiles (from
    :func:`aim_mav.config.load_drone`), not a silent None.
    """
    if not identification.is_known:
        return None
    return load_drone(identification.name, source="identifier", key="class")


def identify_drone(audio_mono: np.ndarray, sample_rate_hz: float, *,
                   identifier: Identifier | None = None) -> tuple[Identification, DroneProfile | None]:
    """Identify the drone in a mono clip and load its profile (None when "unknown").

    For the runtime when the manifest names no drone: ``identifier`` defaults to the
    shipped model (load it once and pass it in when calling repeatedly).
    """
    ident = identifier if identifier is not None else Identifier.load()
    result = ident.identify(audio_mono, sample_rate_hz)
    return result, profile_for(result)
