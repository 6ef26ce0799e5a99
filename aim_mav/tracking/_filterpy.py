"""filterpy's Kalman filters, imported without scipy.stats.

Every module of ``filterpy.kalman`` does ``from filterpy.stats import logpdf``, and
``filterpy.stats`` imports ``scipy.stats`` at module level: 0.5 s, a third of the start-up
of ``aim-mav track`` (``python -X importtime``). ``logpdf`` serves only the filters'
``log_likelihood`` / ``likelihood`` properties, which the tracker never reads.

So ``filterpy.kalman`` is imported with a stand-in ``filterpy.stats`` whose ``logpdf``
imports the real one at its first call; the stand-in leaves ``sys.modules`` right after,
so any later ``import filterpy.stats`` loads the real module. When filterpy was imported
before (by a user's own code), the stand-in is not needed and not used.
"""

from __future__ import annotations

import sys
import types


def _logpdf(*args, **kwargs):
    """``filterpy.stats.logpdf``, imported (with scipy.stats) at the first call."""
    from filterpy.stats import logpdf

    return logpdf(*args, **kwargs)


def _import_kalman():
    if "filterpy.kalman" in sys.modules or "filterpy.stats" in sys.modules:
        import filterpy.kalman

        return filterpy.kalman
    stand_in = types.ModuleType("filterpy.stats", "stand-in while filterpy.kalman is imported (aim_mav)")
    stand_in.logpdf = _logpdf
    sys.modules["filterpy.stats"] = stand_in
    try:
        import filterpy.kalman
    finally:
        if sys.modules.get("filterpy.stats") is stand_in:
            del sys.modules["filterpy.stats"]
    return filterpy.kalman


_kalman = _import_kalman()
ExtendedKalmanFilter = _kalman.ExtendedKalmanFilter
KalmanFilter = _kalman.KalmanFilter

__all__ = ["ExtendedKalmanFilter", "KalmanFilter"]
