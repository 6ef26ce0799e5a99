"""Autopilot parameters: reading ``.parm``/``.params`` files and auditing external navigation.

File formats:

* ArduPilot ``.parm`` (MAVProxy / Mission Planner / SITL ``--defaults``): ``NAME VALUE`` or
  ``NAME,VALUE`` per line, ``#`` starts a comment.
* PX4 ``.params`` (QGroundControl): ``SYSID<TAB>COMPID<TAB>NAME<TAB>VALUE<TAB>TYPE``, ``#``
  comments.

:func:`audit` names each parameter that stops external navigation from working with what
aim-mav sends (position from VISION_POSITION_ESTIMATE/ODOMETRY, velocity, no attitude), and
what to set instead. The ArduPilot values are the ones verified on ArduCopter SITL 4.7
(DESIGN.md): GPS1_TYPE 0, VISO_TYPE 1, EK3_SRC1_POSXY 6, EK3_SRC1_VELXY 0, EK3_SRC1_POSZ 1,
EK3_SRC1_VELZ 0, EK3_SRC1_YAW 1.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from aim_mav.errors import ConfigError

__all__ = ["AuditFinding", "read_param_file", "audit", "DEFAULT_PARAMS", "format_findings"]

Severity = Literal["blocker", "warning", "ok"]


def read_param_file(path: str | os.PathLike[str]) -> dict[str, float]:
    """Parse an ArduPilot ``.parm`` or PX4/QGC ``.params`` file into ``{NAME: value}``."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError as err:
        raise ConfigError(f"{path}: no such parameter file") from err
    out: dict[str, float] = {}
    for lineno, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        parts = line.split("\t") if "\t" in line else line.replace(",", " ").split()
        parts = [p.strip() for p in parts if p.strip()]
        if len(parts) >= 4 and parts[0].isdigit() and parts[1].isdigit():   # QGC: sys comp name value type
            name, value = parts[2], parts[3]
        elif len(parts) == 2:
            name, value = parts
        else:
            raise ConfigError(f"{path}:{lineno}: expected 'NAME VALUE' or QGC 'SYS COMP NAME VALUE TYPE', got {raw!r}")
        try:
            out[name] = float(value)
        except ValueError as err:
            raise ConfigError(f"{path}:{lineno}: {name}: value {value!r} is not a number") from err
    return out


#: What a freshly flashed autopilot reports (the mock autopilot serves these unless told
#: otherwise): defaults that do *not* work with external navigation.
DEFAULT_PARAMS: dict[str, dict[str, float]] = {
    "ardupilot": {
        "AHRS_EKF_TYPE": 3, "EK3_ENABLE": 1, "GPS1_TYPE": 1, "VISO_TYPE": 0, "VISO_DELAY_MS": 10,
        "VISO_POS_M_NSE": 0.2, "VISO_VEL_M_NSE": 0.1, "VISO_QUAL_MIN": 0,
        "EK3_SRC1_POSXY": 3, "EK3_SRC1_VELXY": 3, "EK3_SRC1_POSZ": 1, "EK3_SRC1_VELZ": 3, "EK3_SRC1_YAW": 1,
    },
    "px4": {
        "EKF2_EV_CTRL": 0, "EKF2_HGT_REF": 1, "EKF2_EV_DELAY": 0, "EKF2_GPS_CTRL": 7, "EKF2_EV_QMIN": 0,
        "EKF2_EVP_NOISE": 0.1, "EKF2_EVV_NOISE": 0.1,
    },
}


@dataclass(frozen=True)
class AuditFinding:
    param: str
    value: float | None     # None: the autopilot does not have it
    severity: Severity
    set_to: str             # what to set ("" when fine)
    why: str


def _fmt(v: float | None) -> str:
    if v is None:
        return "absent"
    return str(int(v)) if float(v).is_integer() else f"{v:g}"


def audit(
    params: Mapping[str, float], flavor: str, *, mode: Literal["ext_nav", "gps_input"] = "ext_nav",
    latency_ms: float = 100.0, send_velocity: bool = True,
) -> list[AuditFinding]:
    """Findings for every parameter that matters to external navigation (blockers first).

    ``latency_ms`` is our estimate-to-wire latency budget (tracker window + emission-time
    correction + link), against which VISO_DELAY_MS (<= 250) / EKF2_EV_DELAY (<= 300) are judged.
    """
    if flavor == "ardupilot":
        f = _audit_ardupilot(params, mode=mode, latency_ms=latency_ms, send_velocity=send_velocity)
    elif flavor == "px4":
        f = _audit_px4(params, latency_ms=latency_ms, send_velocity=send_velocity)
    else:
        raise ConfigError(f"flavor {flavor!r}: expected 'ardupilot' or 'px4'")
    order = {"blocker": 0, "warning": 1, "ok": 2}
    return sorted(f, key=lambda x: order[x.severity])


def _get(params: Mapping[str, float], *names: str) -> tuple[str, float | None]:
    for n in names:
        if n in params:
            return n, float(params[n])
    return names[0], None


def _audit_ardupilot(p: Mapping[str, float], *, mode: str, latency_ms: float, send_velocity: bool) -> list[AuditFinding]:
    out: list[AuditFinding] = []

    def add(name: str, value: float | None, ok: bool, set_to: str, why: str, severity: Severity = "blocker") -> None:
        out.append(AuditFinding(name, value, "ok" if ok else severity, "" if ok else set_to, why))

    n, v = _get(p, "AHRS_EKF_TYPE")
    add(n, v, v == 3, "3", "EKF3 is the estimator that fuses external navigation (EK3_SRC*)")
    gps_name, gps = _get(p, "GPS1_TYPE", "GPS_TYPE")  # GPS1_TYPE since 4.6, GPS_TYPE before
    if mode == "gps_input":
        add(gps_name, gps, gps == 14, "14", "GPS_INPUT is read only by a MAVLink GPS driver (type 14)")
        n, v = _get(p, "EK3_SRC1_POSXY")
        add(n, v, v == 3, "3", "position from the (MAVLink) GPS")
        return out
    add(gps_name, gps, gps == 0, "0",
        "indoors a GPS without a fix holds the EKF and arming; verified with GPS1_TYPE 0 (older firmware: GPS_TYPE)")
    n, v = _get(p, "VISO_TYPE")
    add(n, v, v == 1, "1", "VISION_POSITION_ESTIMATE/ODOMETRY are read only when VISO_TYPE = 1 (MAVLink)")
    n, v = _get(p, "EK3_SRC1_POSXY")
    add(n, v, v == 6, "6", "horizontal position must come from ExtNav (6)")
    n, v = _get(p, "EK3_SRC1_VELXY")
    ok = v in (0.0, 6.0) if send_velocity else v == 0.0
    add(n, v, ok, "0" if not send_velocity else "0 or 6",
        "horizontal velocity from none (0) or ExtNav (6, needs VISION_SPEED_ESTIMATE); GPS (3) has no data indoors")
    n, v = _get(p, "EK3_SRC1_POSZ")
    add(n, v, v in (1.0, 6.0), "1", "height from baro (1, verified) or ExtNav (6); GPS height (3) has no data indoors")
    n, v = _get(p, "EK3_SRC1_VELZ")
    ok = v in (0.0, 6.0) if send_velocity else v == 0.0
    add(n, v, ok, "0", "vertical velocity from none (0) or ExtNav (6); GPS (3) has no data indoors")
    n, v = _get(p, "EK3_SRC1_YAW")
    add(n, v, v in (1.0, 8.0), "1",
        "yaw from the compass (1); aim-mav does not measure attitude, so ExtNav yaw (6) gets NaN and never aligns")
    n, v = _get(p, "VISO_DELAY_MS")
    if v is None:
        add(n, v, False, f"{min(250, int(math.ceil(latency_ms)))}", "VISO_* parameters missing: firmware without visual odometry?")
    else:
        good = v <= 250 and abs(v - latency_ms) <= max(30.0, 0.3 * latency_ms)
        add(n, v, good, f"{min(250, int(math.ceil(latency_ms)))}",
            f"delay of our estimates behind real time (budget {latency_ms:.0f} ms; EKF3 allows <= 250 ms)", severity="warning")
    n, v = _get(p, "VISO_QUAL_MIN")
    if v is not None:
        add(n, v, v <= 0, "0", "aim-mav reports quality 0-100; a positive minimum drops low-quality (NLoS) samples",
            severity="warning")
    return out


def _audit_px4(p: Mapping[str, float], *, latency_ms: float, send_velocity: bool) -> list[AuditFinding]:
    out: list[AuditFinding] = []

    def add(name: str, value: float | None, ok: bool, set_to: str, why: str, severity: Severity = "blocker") -> None:
        out.append(AuditFinding(name, value, "ok" if ok else severity, "" if ok else set_to, why))

    n, v = _get(p, "EKF2_EV_CTRL")
    if v is None and "EKF2_AID_MASK" in p:  # PX4 <= 1.13
        mask = int(p["EKF2_AID_MASK"])
        add("EKF2_AID_MASK", float(mask), bool(mask & 8) and not mask & 16, str((mask | 8) & ~16),
            "bit 3 (8) fuses vision position; bit 4 (16, vision yaw) needs an attitude we do not send")
    else:
        iv = int(v) if v is not None else 0
        want = 1 | 2 | (4 if send_velocity else 0)
        ok = bool(iv & 1) and not iv & 8
        add(n, v, ok, str(want),
            "bit 0 horizontal position (1) must be set; bit 1 vertical position (2) and bit 2 velocity (4) "
            "are ours too; bit 3 yaw (8) must be clear (we send no attitude)")
    n, v = _get(p, "EKF2_HGT_REF")
    add(n, v, v in (0.0, 3.0), "3", "height reference vision (3) or baro (0); GPS (1) has no data indoors")
    n, v = _get(p, "EKF2_EV_DELAY")
    good = v is not None and v <= 300 and abs(v - latency_ms) <= max(30.0, 0.3 * latency_ms)
    add(n, v, good, f"{min(300, int(math.ceil(latency_ms)))}",
        f"delay of our estimates behind real time (budget {latency_ms:.0f} ms; EKF2 allows <= 300 ms)", severity="warning")
    n, v = _get(p, "EKF2_GPS_CTRL")
    add(n, v, v in (None, 0.0), "0", "indoors: no GPS fusion, else EKF2 waits for or flips to a GPS that has no fix",
        severity="warning")
    n, v = _get(p, "EKF2_EV_QMIN")
    if v is not None:
        add(n, v, v <= 0, "0", "aim-mav reports quality 0-100; a positive minimum drops low-quality (NLoS) samples",
            severity="warning")
    return out


def format_findings(findings: list[AuditFinding]) -> str:
    """A table: severity, parameter, current value, what to set, why."""
    lines = [f"{'':8} {'parameter':16} {'now':>8} {'set to':>8}  why"]
    for f in findings:
        lines.append(f"{f.severity:8} {f.param:16} {_fmt(f.value):>8} {f.set_to:>8}  {f.why}")
    return "\n".join(lines)
