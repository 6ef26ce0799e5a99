"""Typed, frozen configuration loaded from YAML, validated with errors that say where.

Every loader names the file, the key path and what was expected::

    ConfigError: lab.yaml: arrays[0].position_m: expected a list of 3 numbers, got 'origin'

Unknown keys are warned about (:class:`~aim_mav.errors.AimWarning`) and ignored, so
files written by other tools stay readable (DESIGN.md, "Recording").

A geometry, drone profile or site may be given by *name* (a file under ``params/``,
shipped inside the package as ``aim_mav.params``) or by a *path* relative to the file
that refers to it.
"""

from __future__ import annotations

import math
import os
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml

from aim_mav.errors import AimWarning, ConfigError

__all__ = [
    "Frame",
    "ArrayGeometry",
    "DroneSound",
    "DroneProfile",
    "ArrayPlacement",
    "Box",
    "Room",
    "GeodeticOrigin",
    "Site",
    "Manifest",
    "ManifestArray",
    "Node",
    "load_yaml",
    "load_geometry",
    "load_drone",
    "load_site",
    "load_manifest",
    "params_dir",
    "resolve_named",
    "speed_of_sound_m_s",
    "rotation_matrix",
]

Frame = Literal["quad", "hex", "octo", "y6"]
ROTORS_PER_FRAME: dict[str, int] = {"quad": 4, "hex": 6, "octo": 8, "y6": 6}
Units = Literal["pascal", "full_scale"]


def speed_of_sound_m_s(temperature_c: float) -> float:
    """c = 331.3 * sqrt(1 + T / 273.15) m/s, T in degrees Celsius (dry air)."""
    return 331.3 * math.sqrt(1.0 + temperature_c / 273.15)


def rotation_matrix(yaw_deg: float, pitch_deg: float = 0.0, roll_deg: float = 0.0) -> np.ndarray:
    """Array-to-site rotation R = Rz(yaw) Ry(pitch) Rx(roll); site = R @ array + centre.

    Yaw is counter-clockwise about +z (array x-axis from site east), as DESIGN.md says.
    """
    y, p, r = np.radians([yaw_deg, pitch_deg, roll_deg])
    rz = np.array([[np.cos(y), -np.sin(y), 0.0], [np.sin(y), np.cos(y), 0.0], [0.0, 0.0, 1.0]])
    ry = np.array([[np.cos(p), 0.0, np.sin(p)], [0.0, 1.0, 0.0], [-np.sin(p), 0.0, np.cos(p)]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(r), -np.sin(r)], [0.0, np.sin(r), np.cos(r)]])
    return rz @ ry @ rx


# --------------------------------------------------------------------------------------
# Validated access to parsed YAML
# --------------------------------------------------------------------------------------


class Node:
    """A mapping from a YAML file, with typed getters whose errors name file and key.

    ``Node(data, source="lab.yaml", path="arrays[0]")``; call :meth:`done` once all keys
    have been read, to warn about the ones nobody asked for.
    """

    def __init__(self, data: Any, *, source: str, path: str = "") -> None:
        if not isinstance(data, Mapping):
            where = f"{path}: " if path else ""
            raise ConfigError(f"{source}: {where}expected a mapping of keys, got {_show(data)}")
        self.data = data
        self.source = source
        self.path = path
        self._seen: set[str] = set()

    # -- plumbing ----------------------------------------------------------------------
    def key_path(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def fail(self, key: str, expected: str, value: Any = None, *, got: bool = True) -> ConfigError:
        tail = f", got {_show(value)}" if got else ""
        return ConfigError(f"{self.source}: {self.key_path(key)}: expected {expected}{tail}")

    def has(self, key: str) -> bool:
        return key in self.data

    def raw(self, key: str, default: Any = ...) -> Any:
        self._seen.add(key)
        if key not in self.data or self.data[key] is None:
            if default is ...:
                raise ConfigError(f"{self.source}: missing key '{self.key_path(key)}'")
            return default
        return self.data[key]

    def done(self) -> None:
        for key in self.data:
            if key not in self._seen:
                warnings.warn(
                    f"{self.source}: unknown key '{self.key_path(str(key))}' ignored",
                    AimWarning,
                    stacklevel=3,
                )

    # -- typed getters -----------------------------------------------------------------
    def str(self, key: str, default: Any = ...) -> str:
        v = self.raw(key, default)
        if v is default and default is not ...:
            return v
        if not isinstance(v, str) or not v:
            raise self.fail(key, "a non-empty string", v)
        return v

    def float(
        self, key: str, default: Any = ..., *, min: float | None = None, max: float | None = None,
        strict_min: bool = False,
    ) -> float:
        v = self.raw(key, default)
        if v is default and default is not ...:
            return v
        f = _as_float(v)
        if f is None:
            raise self.fail(key, "a number", v)
        _check_range(self, key, f, min, max, strict_min)
        return f

    def int(self, key: str, default: Any = ..., *, min: int | None = None, max: int | None = None) -> int:
        v = self.raw(key, default)
        if v is default and default is not ...:
            return v
        if isinstance(v, bool) or not isinstance(v, int):
            raise self.fail(key, "an integer", v)
        _check_range(self, key, float(v), min, max, False)
        return int(v)

    def bool(self, key: str, default: Any = ...) -> bool:
        v = self.raw(key, default)
        if not isinstance(v, bool):
            raise self.fail(key, "true or false", v)
        return v

    def choice(self, key: str, choices: Sequence[str], default: Any = ...) -> str:
        v = self.raw(key, default)
        if v not in choices:
            raise self.fail(key, "one of " + "|".join(choices), v)
        return v

    def vector(self, key: str, n: int | None = 3, default: Any = ...) -> tuple[float, ...]:
        v = self.raw(key, default)
        if v is default and default is not ...:
            return v
        what = f"a list of {n} numbers" if n else "a list of numbers"
        if not isinstance(v, Sequence) or isinstance(v, str) or (n is not None and len(v) != n):
            raise self.fail(key, what, v)
        out = tuple(_as_float(x) for x in v)
        if any(x is None for x in out):
            raise self.fail(key, what, v)
        return out  # type: ignore[return-value]

    def matrix(self, key: str, cols: int, default: Any = ...) -> np.ndarray:
        v = self.raw(key, default)
        if v is default and default is not ...:
            return v
        what = f"a list of [{', '.join('xyz'[:cols])}] rows"
        if not isinstance(v, Sequence) or isinstance(v, str) or len(v) == 0:
            raise self.fail(key, what, v)
        rows = []
        for row in v:
            if not isinstance(row, Sequence) or isinstance(row, str) or len(row) != cols:
                raise self.fail(key, what, v)
            vals = [_as_float(x) for x in row]
            if any(x is None for x in vals):
                raise self.fail(key, what, v)
            rows.append(vals)
        return np.array(rows, dtype=float)

    def int_list(self, key: str, default: Any = ...) -> tuple[int, ...]:
        v = self.raw(key, default)
        if v is default and default is not ...:
            return v
        if not isinstance(v, Sequence) or isinstance(v, str) or not all(
            isinstance(x, int) and not isinstance(x, bool) and x >= 0 for x in v
        ):
            raise self.fail(key, "a list of channel numbers (integers >= 0)", v)
        return tuple(int(x) for x in v)

    def child(self, key: str, default: Any = ...) -> Node | None:
        v = self.raw(key, default)
        if v is default and default is not ...:
            return v
        return Node(v, source=self.source, path=self.key_path(key)) if isinstance(v, Mapping) else self._bad_map(key, v)

    def children(self, key: str, default: Any = ...) -> list[Node]:
        v = self.raw(key, default)
        if v is default and default is not ...:
            return v
        if not isinstance(v, Sequence) or isinstance(v, str):
            raise self.fail(key, "a list of mappings", v)
        return [Node(item, source=self.source, path=f"{self.key_path(key)}[{i}]") for i, item in enumerate(v)]

    def _bad_map(self, key: str, v: Any) -> Node:
        raise self.fail(key, "a mapping of keys", v)


def _as_float(v: Any) -> float | None:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    f = float(v)
    return f if math.isfinite(f) else None


def _check_range(node: Node, key: str, f: float, lo: float | None, hi: float | None, strict: bool) -> None:
    if lo is not None and (f < lo or (strict and f <= lo)):
        raise node.fail(key, f"a number {'>' if strict else '>='} {lo:g}", f)
    if hi is not None and f > hi:
        raise node.fail(key, f"a number <= {hi:g}", f)


def _show(v: Any) -> str:
    s = repr(v)
    return s if len(s) <= 60 else s[:57] + "..."


def load_yaml(path: str | os.PathLike[str]) -> Node:
    """Parse a YAML file into a :class:`Node`; a missing or malformed file is a ConfigError."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError as err:
        raise ConfigError(f"{p}: no such file") from err
    except OSError as err:
        raise ConfigError(f"{p}: cannot read ({err.strerror})") from err
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        raise ConfigError(f"{p}: not valid YAML{where}: {getattr(err, 'problem', err)}") from err
    return Node(data if data is not None else {}, source=str(p))


# --------------------------------------------------------------------------------------
# Named parameter files
# --------------------------------------------------------------------------------------


def params_dir() -> Path:
    """The parameter folder: $AIM_MAV_PARAMS if set, else the one shipped in the package."""
    env = os.environ.get("AIM_MAV_PARAMS")
    if env:
        return Path(env)
    return Path(str(resources.files("aim_mav.params")))


def resolve_named(ref: str, kind: str, *, relative_to: Path | None, source: str, key: str) -> Path:
    """Find ``ref`` as a path (relative to ``relative_to``) or as ``params/<kind>/<ref>.yaml``."""
    candidates: list[Path] = []
    looks_like_path = ref.endswith((".yaml", ".yml")) or "/" in ref or os.sep in ref
    if looks_like_path:
        p = Path(ref)
        candidates.append(p if p.is_absolute() or relative_to is None else relative_to / p)
    # a name, possibly in a sub-folder of params/<kind> ("paper/square_10m_los")
    stem = ref[: -len(Path(ref).suffix)] if ref.endswith((".yaml", ".yml")) else ref
    candidates.append(params_dir() / kind / f"{stem}.yaml")
    for c in candidates:
        if c.is_file():
            return c
    known = sorted(f.stem for f in (params_dir() / kind).glob("*.yaml"))
    hint = f" (known: {', '.join(known)})" if known and not looks_like_path else ""
    raise ConfigError(f"{source}: {key}: unknown {kind[:-1] if kind.endswith('s') else kind} '{ref}'{hint}")


# --------------------------------------------------------------------------------------
# Geometry and drone profile
# --------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ArrayGeometry:
    """Microphone positions in the array frame.

    ``mics_m`` [shape=(n_mics, 3)] in metres, in the order the hardware delivers them;
    ``device_channels`` is how many channels the device delivers and ``channels`` which
    of them carry ``mics_m`` (same order).
    """

    name: str
    mics_m: np.ndarray
    device_channels: int
    channels: tuple[int, ...]
    source: str = ""

    @property
    def n_mics(self) -> int:
        return int(self.mics_m.shape[0])

    @property
    def is_planar(self) -> bool:
        return bool(np.ptp(self.mics_m[:, 2]) < 1e-6)

    @property
    def aperture_m(self) -> float:
        d = self.mics_m[:, None, :] - self.mics_m[None, :, :]
        return float(np.sqrt((d**2).sum(-1)).max())


def geometry_from_node(node: Node) -> ArrayGeometry:
    name = node.str("name")
    mics = node.matrix("mics_m", 3)
    if mics.shape[0] < 2:
        raise node.fail("mics_m", "at least 2 microphones", mics.tolist())
    n_dev = node.int("device_channels", mics.shape[0], min=mics.shape[0])
    channels = node.int_list("channels", tuple(range(mics.shape[0])))
    if len(channels) != mics.shape[0]:
        raise node.fail("channels", f"{mics.shape[0]} channel numbers (one per microphone)", list(channels))
    if max(channels) >= n_dev:
        raise node.fail("channels", f"channel numbers below device_channels={n_dev}", list(channels))
    node.raw("notes", None)
    node.done()
    return ArrayGeometry(name, mics, n_dev, channels, node.source)


def load_geometry(ref: str, *, relative_to: Path | None = None, source: str = "<argument>", key: str = "geometry") -> ArrayGeometry:
    """Load an array geometry by name (``respeaker_6mic``) or path."""
    return geometry_from_node(load_yaml(resolve_named(ref, "arrays", relative_to=relative_to, source=source, key=key)))


@dataclass(frozen=True)
class DroneSound:
    """Spectral shape of one rotor's sound, used by the simulator.

    ``harmonics_db[k]`` is the level of harmonic k+1 of the BPF relative to the first;
    ``shaft_line_db`` the once-per-revolution line relative to the BPF; ``broadband_db``
    the broadband rotor noise relative to the total tonal power; ``rpm_jitter`` the
    relative rms wander of rotor speed.
    """

    harmonics_db: tuple[float, ...] = (0.0, -3.0, -6.0, -9.0, -12.0, -15.0, -18.0, -21.0)
    shaft_line_db: float = -15.0
    broadband_db: float = -6.0
    rpm_jitter: float = 0.003


@dataclass(frozen=True)
class DroneProfile:
    """What the tracker and the simulator need to know about a drone type.

    Forces: thrust of rotor i is T_i = (k_T / n^2) F_i^2 with F_i its BPF and n blades;
    k_T follows from hover (sum T_i = m g at F_hover). Drag: F = lambda v|v| (N).
    """

    name: str
    frame: Frame
    n_rotors: int
    n_blades: int
    mass_kg: float
    hover_bpf_hz: float
    spl_1m_db: float
    arm_m: float                   # centre to rotor axis
    drag_h_n_s2_m2: float          # lambda_h of eq. 3
    drag_v_n_s2_m2: float          # lambda_v of eq. 4
    inertia_zz_kg_m2: float        # I of eq. 1
    torque_to_thrust_m: float      # k_Q / k_T: yaw torque per newton of thrust
    max_thrust_to_weight: float
    bpf_range_hz: tuple[float, float]
    sound: DroneSound = field(default_factory=DroneSound)
    source: str = ""

    @property
    def thrust_constant(self) -> float:
        """k_T / n^2 in N/Hz^2 such that sum_i (k_T/n^2) F_hover^2 = m g."""
        return self.mass_kg * 9.80665 / (self.n_rotors * self.hover_bpf_hz**2)


def drone_from_node(node: Node) -> DroneProfile:
    name = node.str("name")
    frame = node.choice("frame", list(ROTORS_PER_FRAME))
    n_rotors = node.int("rotors", ROTORS_PER_FRAME[frame], min=3)
    if n_rotors != ROTORS_PER_FRAME[frame]:
        raise node.fail("rotors", f"{ROTORS_PER_FRAME[frame]} for a {frame} frame", n_rotors)
    hover = node.float("hover_bpf_hz", min=20.0, max=5000.0)
    lo, hi = node.vector("bpf_range_hz", 2, (0.5 * hover, 1.6 * hover))
    if not lo < hover < hi:
        raise node.fail("bpf_range_hz", f"[low, high] around hover_bpf_hz={hover:g}", [lo, hi])
    s = node.child("sound", None)
    sound = DroneSound()
    if s is not None:
        sound = DroneSound(
            harmonics_db=s.vector("harmonics_db", None, sound.harmonics_db),
            shaft_line_db=s.float("shaft_line_db", sound.shaft_line_db),
            broadband_db=s.float("broadband_db", sound.broadband_db),
            rpm_jitter=s.float("rpm_jitter", sound.rpm_jitter, min=0.0, max=0.2),
        )
        s.done()
    profile = DroneProfile(
        name=name,
        frame=frame,  # type: ignore[arg-type]
        n_rotors=n_rotors,
        n_blades=node.int("blades", min=1, max=8),
        mass_kg=node.float("mass_kg", min=0.0, strict_min=True),
        hover_bpf_hz=hover,
        spl_1m_db=node.float("spl_1m_db", min=20.0, max=140.0),
        arm_m=node.float("arm_m", min=0.0, strict_min=True),
        drag_h_n_s2_m2=node.float("drag_h_n_s2_m2", min=0.0, strict_min=True),
        drag_v_n_s2_m2=node.float("drag_v_n_s2_m2", min=0.0, strict_min=True),
        inertia_zz_kg_m2=node.float("inertia_zz_kg_m2", min=0.0, strict_min=True),
        torque_to_thrust_m=node.float("torque_to_thrust_m", min=0.0, strict_min=True),
        max_thrust_to_weight=node.float("max_thrust_to_weight", min=1.0, strict_min=True),
        bpf_range_hz=(lo, hi),
        sound=sound,
        source=node.source,
    )
    node.raw("notes", None)
    node.done()
    return profile


def load_drone(ref: str, *, relative_to: Path | None = None, source: str = "<argument>", key: str = "drone") -> DroneProfile:
    """Load a drone profile by name (``dji_mini2``) or path."""
    return drone_from_node(load_yaml(resolve_named(ref, "drones", relative_to=relative_to, source=source, key=key)))


# --------------------------------------------------------------------------------------
# Sites: room, obstacles, arrays
# --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Box:
    """An axis-aligned box in the site frame (an obstacle such as a shelf)."""

    name: str
    min_m: tuple[float, float, float]
    max_m: tuple[float, float, float]


@dataclass(frozen=True)
class Room:
    """A box room; reflection coefficients are pressure amplitude ratios in [0, 1)."""

    min_m: tuple[float, float, float]
    max_m: tuple[float, float, float]
    reflection: Mapping[str, float]   # keys: floor, ceiling, west, east, south, north


@dataclass(frozen=True)
class GeodeticOrigin:
    lat_deg: float
    lon_deg: float
    alt_m: float


@dataclass(frozen=True, eq=False)
class ArrayPlacement:
    """One array in the site: its geometry and pose (array frame -> site frame)."""

    id: str
    geometry: ArrayGeometry
    position_m: tuple[float, float, float]
    yaw_deg: float = 0.0
    pitch_deg: float = 0.0
    roll_deg: float = 0.0
    device: str | None = None       # live capture: a sounddevice name fragment or index
    channels: tuple[int, ...] = ()  # device channel of each geometry microphone

    @property
    def rotation(self) -> np.ndarray:
        return rotation_matrix(self.yaw_deg, self.pitch_deg, self.roll_deg)

    def mics_site_m(self) -> np.ndarray:
        """Microphone positions in the site frame [shape=(n_mics, 3)]."""
        return self.geometry.mics_m @ self.rotation.T + np.asarray(self.position_m)


@dataclass(frozen=True)
class Site:
    name: str
    arrays: tuple[ArrayPlacement, ...]
    room: Room | None = None
    obstacles: tuple[Box, ...] = ()
    temperature_c: float = 20.0
    origin: GeodeticOrigin | None = None
    drone: str | None = None        # profile name or path for live runs; None: identify
    source: str = ""

    @property
    def speed_of_sound_m_s(self) -> float:
        return speed_of_sound_m_s(self.temperature_c)


_SURFACES = ("floor", "ceiling", "west", "east", "south", "north")


def _box_from(node: Node, default_name: str) -> Box:
    lo = node.vector("min_m")
    hi = node.vector("max_m")
    if not all(a < b for a, b in zip(lo, hi)):
        raise node.fail("max_m", f"each coordinate above min_m={list(lo)}", list(hi))
    return Box(node.str("name", default_name), lo, hi)  # type: ignore[arg-type]


def _room_from(node: Node) -> Room:
    lo = node.vector("min_m")
    hi = node.vector("max_m")
    if not all(a < b for a, b in zip(lo, hi)):
        raise node.fail("max_m", f"each coordinate above min_m={list(lo)}", list(hi))
    refl = {s: 0.0 for s in _SURFACES}
    r = node.child("reflection", None)
    if r is not None:
        walls = r.float("walls", 0.0, min=0.0, max=0.99)
        for s in ("west", "east", "south", "north"):
            refl[s] = walls
        for s in _SURFACES:
            if r.has(s):
                refl[s] = r.float(s, min=0.0, max=0.99)
        r.done()
    node.done()
    return Room(lo, hi, refl)  # type: ignore[arg-type]


def _origin_from(node: Node) -> GeodeticOrigin:
    o = GeodeticOrigin(
        node.float("lat_deg", min=-90, max=90),
        node.float("lon_deg", min=-180, max=180),
        node.float("alt_m", 0.0),
    )
    node.done()
    return o


def placement_from_node(node: Node, *, relative_to: Path | None) -> ArrayPlacement:
    geom = load_geometry(node.str("geometry"), relative_to=relative_to, source=node.source, key=node.key_path("geometry"))
    channels = node.int_list("channels", geom.channels)
    if len(channels) != geom.n_mics:
        raise node.fail("channels", f"{geom.n_mics} channel numbers for {geom.name}", list(channels))
    device = node.raw("device", None)
    if device is not None and not isinstance(device, (str, int)):
        raise node.fail("device", "a device name or index", device)
    return ArrayPlacement(
        id=str(node.raw("id")),
        geometry=geom,
        position_m=node.vector("position_m"),  # type: ignore[arg-type]
        yaw_deg=node.float("yaw_deg", 0.0),
        pitch_deg=node.float("pitch_deg", 0.0),
        roll_deg=node.float("roll_deg", 0.0),
        device=None if device is None else str(device),
        channels=channels,
    )


def site_from_node(node: Node, *, relative_to: Path | None) -> Site:
    arrays = []
    for a in node.children("arrays"):
        arrays.append(placement_from_node(a, relative_to=relative_to))
        a.done()
    if not arrays:
        raise node.fail("arrays", "at least one array", [])
    ids = [a.id for a in arrays]
    if len(set(ids)) != len(ids):
        raise node.fail("arrays", "distinct array ids", ids)
    room_node = node.child("room", None)
    obstacles = []
    for i, b in enumerate(node.children("obstacles", [])):
        obstacles.append(_box_from(b, f"obstacle{i}"))
        b.done()
    origin_node = node.child("origin", None)
    site = Site(
        name=node.str("name", Path(node.source).stem),
        arrays=tuple(arrays),
        room=_room_from(room_node) if room_node is not None else None,
        obstacles=tuple(obstacles),
        temperature_c=node.float("temperature_c", 20.0, min=-40.0, max=60.0),
        origin=_origin_from(origin_node) if origin_node is not None else None,
        drone=node.str("drone", None),
        source=node.source,
    )
    return site


def load_site(ref: str | os.PathLike[str], *, relative_to: Path | None = None) -> Site:
    """Load a site file by name (under params/sites) or path; warns about unknown keys."""
    ref = str(ref)
    path = Path(ref) if Path(ref).is_file() else resolve_named(ref, "sites", relative_to=relative_to, source="<argument>", key="site")
    node = load_yaml(path)
    site = site_from_node(node, relative_to=path.parent)
    node.done()
    return site


# --------------------------------------------------------------------------------------
# Recording manifest (DESIGN.md, "Recording")
# --------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ManifestArray:
    placement: ArrayPlacement
    wav_path: Path

    @property
    def id(self) -> str:
        return self.placement.id


@dataclass(frozen=True, eq=False)
class Manifest:
    """A recording: per array a WAV and its pose, plus what the tracker needs to know."""

    path: Path
    sample_rate_hz: int
    speed_of_sound_m_s: float
    arrays: tuple[ManifestArray, ...]
    drone: DroneProfile | None = None
    temperature_c: float | None = None
    takeoff_m: tuple[float, float, float] | None = None
    units: Units = "full_scale"
    route_m: np.ndarray | None = None        # [shape=(n_waypoints, 3)] predefined route
    origin: GeodeticOrigin | None = None
    truth_csv: Path | None = None            # truth.csv beside the manifest, when present

    def array(self, array_id: str) -> ManifestArray:
        for a in self.arrays:
            if a.id == array_id:
                return a
        raise ConfigError(f"{self.path}: no array '{array_id}' (arrays: {', '.join(a.id for a in self.arrays)})")


def load_manifest(path: str | os.PathLike[str]) -> Manifest:
    """Read a recording manifest (YAML). WAV contents are checked by aim_mav.audio."""
    path = Path(path)
    node = load_yaml(path)
    base = path.parent
    rate = node.int("sample_rate_hz", min=8000, max=384000)
    if node.has("speed_of_sound_m_s"):
        c = node.float("speed_of_sound_m_s", min=300.0, max=380.0)
        temp = node.float("temperature_c", None, min=-40.0, max=60.0)
    else:
        temp = node.float("temperature_c", 20.0, min=-40.0, max=60.0)
        c = speed_of_sound_m_s(temp)
    drone_ref = node.raw("drone", None)
    drone = None
    if drone_ref is not None:
        if not isinstance(drone_ref, str):
            raise node.fail("drone", "a profile name or path", drone_ref)
        drone = load_drone(drone_ref, relative_to=base, source=str(path), key="drone")
    arrays = []
    for a in node.children("arrays"):
        placement = placement_from_node(a, relative_to=base)
        wav = a.str("wav")
        arrays.append(ManifestArray(placement, base / wav))
        a.done()
    if not arrays:
        raise node.fail("arrays", "at least one array", [])
    ids = [a.id for a in arrays]
    if len(set(ids)) != len(ids):
        raise node.fail("arrays", "distinct array ids", ids)
    route = node.matrix("route_m", 3, None)
    origin_node = node.child("origin", None)
    truth = base / "truth.csv"
    manifest = Manifest(
        path=path,
        sample_rate_hz=rate,
        speed_of_sound_m_s=c,
        arrays=tuple(arrays),
        drone=drone,
        temperature_c=temp,
        takeoff_m=node.vector("takeoff_m", 3, None),  # type: ignore[arg-type]
        units=node.choice("units", ["pascal", "full_scale"], "full_scale"),  # type: ignore[arg-type]
        route_m=route,
        origin=_origin_from(origin_node) if origin_node is not None else None,
        truth_csv=truth if truth.is_file() else None,
    )
    node.done()
    return manifest
