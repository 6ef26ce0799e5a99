"""The package's errors: one base class, a few subclasses.

The CLI turns any :class:`AimError` into one line on stderr and exit status 2.
"""

from __future__ import annotations

__all__ = ["AimError", "ConfigError", "AudioFormatError", "LinkError", "AimWarning"]


class AimError(Exception):
    """Base class of every error aim-mav raises on purpose."""


class ConfigError(AimError):
    """A YAML file (manifest, scenario, site, geometry, profile) is missing, malformed or invalid."""


class AudioFormatError(AimError):
    """Audio disagrees with what its manifest or geometry says (channels, rate, length, type)."""


class LinkError(AimError):
    """A MAVLink connection cannot be opened or used."""


class AimWarning(UserWarning):
    """Something was accepted but is probably not what the user meant (an unknown key, ...)."""
