"""The one place that loads pymavlink: the MAVLink 2 ``ardupilotmega`` dialect module.

pymavlink's ``mavutil`` writes ``MAVLINK_DIALECT``/``MAVLINK20`` into ``os.environ`` and keeps
the dialect in module globals when imported. We do not need it for UDP/TCP: the generated
dialect module ``pymavlink.dialects.v20.ardupilotmega`` (a superset of ``common``) is plain
definitions, so it is imported directly, lazily, on first use. MAVLink 2 is therefore set
explicitly by the module choice (``v20``), not by an environment variable. ``mavutil`` is
never imported by aim-mav (transports are ours: :mod:`aim_mav.mavlink.transport`).
"""

from __future__ import annotations

import functools
from types import ModuleType
from typing import Any

__all__ = ["mavlink", "new_mav"]


@functools.cache
def mavlink() -> ModuleType:
    """The MAVLink 2 ``ardupilotmega`` dialect module (imported on first call)."""
    from pymavlink.dialects.v20 import ardupilotmega

    return ardupilotmega


class _NullFile:
    def write(self, _buf: bytes) -> None:  # pragma: no cover - never called, we pack ourselves
        pass


def new_mav(system_id: int, component_id: int) -> Any:
    """A MAVLink 2 protocol object (packing, parsing, signing) that writes nowhere.

    ``robust_parsing`` is on: garbage on the wire becomes ``BAD_DATA`` records instead of
    exceptions, which is what a link that must keep running needs.
    """
    m = mavlink()
    mav = m.MAVLink(_NullFile(), srcSystem=system_id, srcComponent=component_id)
    mav.robust_parsing = True
    return mav
