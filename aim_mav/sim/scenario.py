"""Scenario files: what to simulate (site, drone, flight plan, noise), validated.

A scenario is YAML::

    name: default
    base: other.yaml              # optional: start from another scenario (deep merge;
                                  # mappings merge, lists and values replace)
    site: lab_10m                 # a name under params/sites, a path, or an inline site
    drone: dji_mini2              # a name under params/drones or a path
    sample_rate_hz: 48000
    temperature_c: 20.0           # default: the site's
    start_m: [5.0, 5.0, 1.5]      # where the plan starts (hovering); yaw below
    start_yaw_deg: 0.0
    duration_s: 20.0              # optional: default the plan's length (+ hover padding)
    takeoff_m: [5.0, 5.0, 0.0]    # optional manifest extra (default start_m if it is on the floor)
    route_m: [[...], ...]         # optional manifest extra; or route_from_plan: true
    plan:                         # segments, each a one-key mapping
      - hover: {duration_s: 2}
      - vertical: {dz_m: 1.0, speed_m_s: 0.5}          # or to_z_m
      - horizontal: {dx_m: 3, dy_m: 0, speed_m_s: 1.5}  # or to_m: [x, y]; or distance_m with
                                                        # heading_deg (site) or direction
                                                        # forward|back|left|right (body)
      - yaw: {angle_deg: 90, rate_deg_s: 45}            # or to_deg (absolute)
      - move: {by_m: [2, 0, 1], speed_m_s: 1, yaw_deg: 90}   # combined; or to_m, yaw_to_deg
      - waypoints: {points_m: [[..], ..], speed_m_s: 1, pause_s: 1, face_motion: false}
    noise:
      ambient_db: 35              # diffuse ambient SPL (omit for none)
      ambient_slope_db_oct: -3
      mic_self_noise_db: 35       # equivalent input noise of each microphone
      interferers:
        - {kind: tone, frequency_hz: 300, spl_1m_db: 60, position_m: [2, 0, 1]}
        - {kind: band, frequency_hz: 600, bandwidth_hz: 60, spl_1m_db: 55, position_m: [...]}
        - {kind: speech, spl_1m_db: 60, position_m: [...]}
    flight: {accel_m_s2: 1.0, yaw_accel_deg_s2: 180, pitch_moment_coeff: 0.01, yaw_drag_coeff: 0.02}
    render: {reflections: true, air_absorption: true}
"""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from aim_mav.config import DroneProfile, Node, Site, load_drone, load_yaml, resolve_named, site_from_node
from aim_mav.config import load_site as _load_site
from aim_mav.errors import ConfigError
from aim_mav.sim.flight import FlightParams, Segment

__all__ = ["Scenario", "Interferer", "NoiseSpec", "load_scenario", "scenario_from_node"]


@dataclass(frozen=True)
class Interferer:
    """A static noise source: ``kind`` tone|band|speech at ``position_m``, ``spl_1m_db`` at 1 m."""

    kind: str
    position_m: tuple[float, float, float]
    spl_1m_db: float
    frequency_hz: float = 0.0
    bandwidth_hz: float = 0.0


@dataclass(frozen=True)
class NoiseSpec:
    ambient_db: float | None = None
    ambient_slope_db_oct: float = -3.0
    mic_self_noise_db: float | None = 35.0
    interferers: tuple[Interferer, ...] = ()


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario (see the module docstring for the YAML)."""

    name: str
    site: Site
    drone: DroneProfile
    plan: tuple[Segment, ...]
    start_m: tuple[float, float, float]
    start_yaw_deg: float = 0.0
    duration_s: float | None = None
    sample_rate_hz: int = 48000
    temperature_c: float = 20.0
    noise: NoiseSpec = field(default_factory=NoiseSpec)
    flight: FlightParams = field(default_factory=FlightParams)
    reflections: bool = True
    air_absorption: bool = True
    takeoff_m: tuple[float, float, float] | None = None
    route_m: np.ndarray | None = None
    source: str = ""


def _merge(base: dict, over: Mapping) -> dict:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if isinstance(v, Mapping) and isinstance(out.get(k), Mapping):
            out[k] = _merge(dict(out[k]), v)
        else:
            out[k] = copy.deepcopy(v)
    return out


def _read_with_base(path: Path, depth: int = 0) -> dict:
    node = load_yaml(path)
    data = dict(node.data)
    if "base" in data:
        ref = data.pop("base")
        if not isinstance(ref, str) or not ref:
            raise ConfigError(f"{path}: base: expected a scenario path, got {ref!r}")
        if depth > 8:
            raise ConfigError(f"{path}: base: more than 8 levels of base scenarios (a loop?)")
        bp = Path(ref) if Path(ref).is_absolute() else path.parent / ref
        if not bp.is_file():
            bp2 = resolve_named(ref, "scenarios", relative_to=path.parent, source=str(path), key="base")
            bp = bp2
        data = _merge(_read_with_base(bp, depth + 1), data)
    return data


def load_scenario(path: str | os.PathLike[str]) -> Scenario:
    """Load and validate a scenario file (a path, or a name under params/scenarios)."""
    p = Path(path)
    if not p.is_file():
        p = resolve_named(str(path), "scenarios", relative_to=None, source="<argument>", key="scenario")
    data = _read_with_base(p)
    return scenario_from_node(Node(data, source=str(p)), relative_to=p.parent)


class _Cursor:
    def __init__(self, pos: tuple[float, float, float], yaw_deg: float) -> None:
        self.pos = np.asarray(pos, float)
        self.yaw_deg = yaw_deg
        self.corners = [self.pos.copy()]


def _speed(n: Node, default: float) -> float:
    return n.float("speed_m_s", default, min=0.0, strict_min=True, max=30.0)


def _segments(item: Node, cur: _Cursor) -> list[Segment]:
    kinds = ("hover", "vertical", "horizontal", "yaw", "move", "waypoints")
    keys = list(item.data)
    if len(keys) != 1 or keys[0] not in kinds:
        raise ConfigError(f"{item.source}: {item.path}: expected one of {'|'.join(kinds)} as the only key, got {keys!r}")
    kind = keys[0]
    n = item.child(kind, {}) if item.data[kind] is not None else Node({}, source=item.source, path=item.key_path(kind))
    out: list[Segment] = []
    if kind == "hover":
        out.append(Segment("hover", duration_s=n.float("duration_s", min=0.0)))
    elif kind == "vertical":
        if n.has("to_z_m"):
            dz = n.float("to_z_m") - cur.pos[2]
        else:
            dz = n.float("dz_m")
        out.append(Segment("vertical", delta_m=(0.0, 0.0, dz), speed_m_s=_speed(n, 0.5)))
    elif kind == "horizontal":
        if n.has("to_m"):
            x, y = n.vector("to_m", 2)
            d = (x - cur.pos[0], y - cur.pos[1])
        elif n.has("distance_m"):
            dist = n.float("distance_m", min=0.0)
            if n.has("heading_deg"):
                h = math.radians(n.float("heading_deg"))
            else:
                rel = {"forward": 0.0, "left": 90.0, "back": 180.0, "right": -90.0}
                h = math.radians(cur.yaw_deg + rel[n.choice("direction", list(rel), "forward")])
            d = (dist * math.cos(h), dist * math.sin(h))
        else:
            d = (n.float("dx_m", 0.0), n.float("dy_m", 0.0))
        out.append(Segment("horizontal", delta_m=(d[0], d[1], 0.0), speed_m_s=_speed(n, 1.0)))
    elif kind == "yaw":
        a = n.float("to_deg") - cur.yaw_deg if n.has("to_deg") else n.float("angle_deg")
        out.append(Segment("yaw", yaw_delta_deg=a, yaw_rate_deg_s=n.float("rate_deg_s", 45.0, min=0.0, strict_min=True)))
    elif kind == "move":
        if n.has("to_m"):
            d = tuple(np.asarray(n.vector("to_m"), float) - cur.pos)
        else:
            d = n.vector("by_m")
        a = n.float("yaw_to_deg") - cur.yaw_deg if n.has("yaw_to_deg") else n.float("yaw_deg", 0.0)
        out.append(Segment("move", delta_m=tuple(float(v) for v in d), speed_m_s=_speed(n, 1.0), yaw_delta_deg=a,
                           yaw_rate_deg_s=n.float("yaw_rate_deg_s", 45.0, min=0.0, strict_min=True)))
    else:  # waypoints
        pts = n.matrix("points_m", 3)
        speed = _speed(n, 1.0)
        pause = n.float("pause_s", 0.0, min=0.0)
        face = n.bool("face_motion", False)
        rate = n.float("yaw_rate_deg_s", 45.0, min=0.0, strict_min=True)
        pos = cur.pos.copy()
        yaw = cur.yaw_deg
        for p in pts:
            d = p - pos
            if face and math.hypot(d[0], d[1]) > 1e-6:
                want = math.degrees(math.atan2(d[1], d[0]))
                turn = (want - yaw + 180.0) % 360.0 - 180.0
                if abs(turn) > 1e-6:
                    out.append(Segment("yaw", yaw_delta_deg=turn, yaw_rate_deg_s=rate))
                    yaw += turn
            kind_leg = "horizontal" if abs(d[2]) < 1e-9 else ("vertical" if math.hypot(d[0], d[1]) < 1e-9 else "move")
            out.append(Segment(kind_leg, delta_m=tuple(float(v) for v in d), speed_m_s=speed))
            if pause > 0:
                out.append(Segment("hover", duration_s=pause))
            pos = p.copy()
    n.done()
    for s in out:
        cur.pos = cur.pos + np.asarray(s.delta_m)
        cur.yaw_deg += s.yaw_delta_deg
        if np.linalg.norm(s.delta_m) > 0:
            cur.corners.append(cur.pos.copy())
    return out


def _interferer(n: Node) -> Interferer:
    kind = n.choice("kind", ["tone", "band", "speech"])
    f = n.float("frequency_hz", min=1.0, max=24000.0) if kind in ("tone", "band") else 0.0
    bw = n.float("bandwidth_hz", 50.0, min=1.0) if kind == "band" else 0.0
    it = Interferer(kind, n.vector("position_m"), n.float("spl_1m_db", min=-20.0, max=140.0), f, bw)  # type: ignore[arg-type]
    n.done()
    return it


def scenario_from_node(node: Node, *, relative_to: Path) -> Scenario:
    """Validate a parsed scenario mapping (see module docstring)."""
    name = node.str("name", Path(node.source).stem)
    site_ref = node.raw("site")
    if isinstance(site_ref, str):
        site = _load_site_ref(site_ref, relative_to, node)
    elif isinstance(site_ref, Mapping):
        sn = node.child("site")
        site = site_from_node(sn, relative_to=relative_to)  # type: ignore[arg-type]
        sn.done()  # type: ignore[union-attr]
    else:
        raise node.fail("site", "a site name, a path or a mapping", site_ref)
    drone_ref = node.raw("drone")
    if not isinstance(drone_ref, str) or not drone_ref:
        raise node.fail("drone", "a drone profile name or path", drone_ref)
    drone = load_drone(drone_ref, relative_to=relative_to, source=node.source, key="drone")
    rate = node.int("sample_rate_hz", 48000, min=8000, max=192000)
    temp = node.float("temperature_c", site.temperature_c, min=-40.0, max=60.0)
    start = node.vector("start_m")
    yaw0 = node.float("start_yaw_deg", 0.0)
    cur = _Cursor(start, yaw0)  # type: ignore[arg-type]
    plan: list[Segment] = []
    items = node.children("plan")
    if not items:
        raise node.fail("plan", "at least one segment", [])
    for it in items:
        plan.extend(_segments(it, cur))
    duration = node.float("duration_s", None, min=0.0, strict_min=True)
    fn = node.child("flight", None)
    flight = FlightParams()
    if fn is not None:
        flight = FlightParams(
            accel_m_s2=fn.float("accel_m_s2", flight.accel_m_s2, min=0.05, max=20.0),
            yaw_accel_deg_s2=fn.float("yaw_accel_deg_s2", flight.yaw_accel_deg_s2, min=1.0),
            pitch_moment_coeff=fn.float("pitch_moment_coeff", flight.pitch_moment_coeff, min=0.0, max=1.0),
            yaw_drag_coeff=fn.float("yaw_drag_coeff", flight.yaw_drag_coeff, min=0.0, max=1.0),
            jitter_time_s=fn.float("jitter_time_s", flight.jitter_time_s, min=0.01),
            control_rate_hz=fn.float("control_rate_hz", flight.control_rate_hz, min=50.0, max=2000.0),
        )
        fn.done()
    nn = node.child("noise", None)
    noise = NoiseSpec()
    if nn is not None:
        noise = NoiseSpec(
            ambient_db=nn.float("ambient_db", None, min=-20.0, max=130.0),
            ambient_slope_db_oct=nn.float("ambient_slope_db_oct", -3.0, min=-12.0, max=6.0),
            mic_self_noise_db=nn.float("mic_self_noise_db", 35.0, min=-20.0, max=100.0),
            interferers=tuple(_interferer(i) for i in nn.children("interferers", [])),
        )
        nn.done()
    rn = node.child("render", None)
    reflections, air = True, True
    if rn is not None:
        reflections = rn.bool("reflections", True)
        air = rn.bool("air_absorption", True)
        rn.done()
    takeoff = node.vector("takeoff_m", 3, None)
    if takeoff is None and start[2] <= 0.05:
        takeoff = start
    route = node.matrix("route_m", 3, None)
    if route is None and node.bool("route_from_plan", False):
        route = np.array(cur.corners)
    for k in ("notes", "description", "figure"):
        node.raw(k, None)
    node.done()
    return Scenario(
        name=name, site=site, drone=drone, plan=tuple(plan), start_m=start, start_yaw_deg=yaw0,  # type: ignore[arg-type]
        duration_s=duration, sample_rate_hz=rate, temperature_c=temp, noise=noise, flight=flight,
        reflections=reflections, air_absorption=air, takeoff_m=takeoff, route_m=route, source=node.source,  # type: ignore[arg-type]
    )


def _load_site_ref(ref: str, relative_to: Path, node: Node) -> Site:
    looks_like_path = ref.endswith((".yaml", ".yml")) or "/" in ref
    if looks_like_path:
        p = Path(ref) if Path(ref).is_absolute() else relative_to / ref
        if not p.is_file():
            raise ConfigError(f"{node.source}: site: no such site file '{ref}'")
        return _load_site(p)
    path = resolve_named(ref, "sites", relative_to=relative_to, source=node.source, key="site")
    return _load_site(path)

