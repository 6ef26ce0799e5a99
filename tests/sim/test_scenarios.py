"""Every shipped scenario and site loads; the paper's layouts do what their comments say."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from aim_mav.config import load_site
from aim_mav.sim import fly, load_scenario, plan_duration_s
from aim_mav.sim.render import check_geometry
from aim_mav.sim.propagation import leg_detour

PARAMS = Path(__file__).resolve().parents[2] / "params"
SCENARIOS = sorted((PARAMS / "scenarios").rglob("*.yaml"))


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.stem)
def test_scenario_loads(path, recwarn):
    s = load_scenario(path)
    assert plan_duration_s(list(s.plan), s.flight) > 5.0
    st = fly(list(s.plan), s.drone, start_m=s.start_m, start_yaw_deg=s.start_yaw_deg, params=s.flight)
    check_geometry(s, st)  # inside the room, clear of every obstacle
    assert not [w for w in recwarn if "unknown key" in str(w.message) or "obstacle" in str(w.message)]


def test_readme_lists_every_paper_scenario():
    text = (PARAMS / "scenarios" / "paper" / "README.md").read_text()
    for p in SCENARIOS:
        if p.parent.name == "paper":
            assert p.name in text, p.name


def test_default_scenario_is_short():
    s = load_scenario(PARAMS / "scenarios" / "default.yaml")
    assert 15.0 < plan_duration_s(list(s.plan), s.flight) < 30.0
    assert {seg.motion for seg in s.plan} == {"hover", "vertical", "horizontal", "yaw"}


def _blocked_everywhere(site_name: str, points: np.ndarray, arrays: list[str]) -> np.ndarray:
    site = load_site(site_name)
    out = np.zeros(len(points), bool)
    for a in site.arrays:
        if a.id not in arrays:
            continue
        centre = np.broadcast_to(np.asarray(a.position_m), points.shape)
        blocked = np.zeros(len(points), bool)
        for box in site.obstacles:
            blocked |= leg_detour(points, centre, box, floor_z_m=0.0)[0]
        out = out | ~blocked  # True where some array sees the point
    return ~out


def test_nlos_site_blocks_every_direct_path_from_the_10m_square():
    s = np.linspace(4.0, 14.0, 41)
    edge = np.concatenate([np.stack([s, np.full_like(s, y), np.full_like(s, 1.5)], -1) for y in (4.0, 14.0)]
                          + [np.stack([np.full_like(s, x), s, np.full_like(s, 1.5)], -1) for x in (4.0, 14.0)])
    assert _blocked_everywhere("paper_lab_nlos", edge, ["a1"]).all()


def test_warehouse_region_c_is_hidden_from_mic1_to_mic3():
    x, y = np.meshgrid(np.linspace(22.0, 29.0, 8), np.linspace(1.0, 15.0, 8))
    pts = np.stack([x.ravel(), y.ravel(), np.full(x.size, 2.0)], -1)
    assert _blocked_everywhere("warehouse_fig18_3arrays", pts, ["mic1", "mic2", "mic3"]).all()
    # the fourth array (point X) sees region C
    assert not _blocked_everywhere("warehouse_fig18_4arrays", pts, ["mic4"]).any()


def test_plos_site_hides_the_drone_on_part_of_the_10m_square():
    s = np.linspace(4.0, 14.0, 41)
    edge = np.concatenate([np.stack([s, np.full_like(s, y), np.full_like(s, 1.5)], -1) for y in (4.0, 14.0)]
                          + [np.stack([np.full_like(s, x), s, np.full_like(s, 1.5)], -1) for x in (4.0, 14.0)])
    hidden = _blocked_everywhere("paper_lab_plos", edge, ["a1"]).mean()
    assert 0.05 < hidden < 0.5, hidden
