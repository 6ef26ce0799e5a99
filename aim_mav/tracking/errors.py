"""The tracker's input error (an :class:`~aim_mav.errors.AimError`, so the CLI prints one line)."""

from __future__ import annotations

from aim_mav.errors import AimError

__all__ = ["TrackingError"]


class TrackingError(AimError):
    """Input the tracker cannot use: wrong shapes, unknown array ids, time running backwards."""
