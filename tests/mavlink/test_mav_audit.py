"""audit: parameters read from a (mock) autopilot over MAVLink; our params files pass it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from aim_mav.cli import main
from aim_mav.errors import ConfigError, LinkError
from aim_mav.mavlink.fetch import fetch_params
from aim_mav.mavlink.mock import MockAutopilot
from aim_mav.mavlink.params import DEFAULT_PARAMS, audit, read_param_file

PARAMS = Path(__file__).resolve().parents[2] / "params" / "autopilot"


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_factory_defaults_are_blocked_with_names_and_fixes(flavor):
    f = {x.param: x for x in audit(DEFAULT_PARAMS[flavor], flavor)}
    if flavor == "ardupilot":
        for name, want in (("VISO_TYPE", "1"), ("EK3_SRC1_POSXY", "6"), ("GPS1_TYPE", "0"), ("EK3_SRC1_VELXY", "0 or 6")):
            assert f[name].severity == "blocker" and f[name].set_to == want
        assert f["EK3_SRC1_YAW"].severity == "ok"
    else:
        assert f["EKF2_EV_CTRL"].severity == "blocker" and f["EKF2_EV_CTRL"].set_to == "7"
        assert f["EKF2_HGT_REF"].severity == "blocker"
        assert f["EKF2_GPS_CTRL"].severity == "warning"
        assert f["EKF2_EV_DELAY"].severity == "warning"


def test_yaw_from_ext_nav_is_a_blocker():
    p = read_param_file(PARAMS / "aim_mav_ardupilot.parm") | {"EK3_SRC1_YAW": 6}
    f = {x.param: x for x in audit(p, "ardupilot")}
    assert f["EK3_SRC1_YAW"].severity == "blocker" and "NaN" in f["EK3_SRC1_YAW"].why
    f = {x.param: x for x in audit({"EKF2_EV_CTRL": 15, "EKF2_HGT_REF": 0}, "px4")}
    assert f["EKF2_EV_CTRL"].severity == "blocker"


def test_older_names_gps_type_and_aid_mask():
    p = read_param_file(PARAMS / "aim_mav_ardupilot.parm")
    p.pop("GPS1_TYPE")
    f = {x.param: x for x in audit(p | {"GPS_TYPE": 1}, "ardupilot")}
    assert f["GPS_TYPE"].severity == "blocker"
    f = {x.param: x for x in audit({"EKF2_AID_MASK": 1, "EKF2_HGT_REF": 3}, "px4")}
    assert f["EKF2_AID_MASK"].severity == "blocker" and f["EKF2_AID_MASK"].set_to == "9"


@pytest.mark.parametrize("flavor,fname", [("ardupilot", "aim_mav_ardupilot.parm"), ("px4", "aim_mav_px4.params")])
def test_shipped_param_files_have_no_blocker_and_every_line_commented(flavor, fname):
    path = PARAMS / fname
    findings = audit(read_param_file(path), flavor)
    assert not [f for f in findings if f.severity != "ok"], findings
    lines = path.read_text().splitlines()
    for i, ln in enumerate(lines):
        if ln and not ln.startswith("#"):
            assert lines[i - 1].startswith("#") and len(lines[i - 1]) > 10, f"{fname}:{i + 1} has no comment above it"


def test_param_file_errors(tmp_path):
    bad = tmp_path / "bad.parm"
    bad.write_text("VISO_TYPE one\n")
    with pytest.raises(ConfigError, match=r"bad.parm:1: VISO_TYPE: value 'one' is not a number"):
        read_param_file(bad)
    bad.write_text("JUST_A_NAME\n")
    with pytest.raises(ConfigError, match=r"bad.parm:1: expected 'NAME VALUE'"):
        read_param_file(bad)
    with pytest.raises(ConfigError, match="no such parameter file"):
        read_param_file(tmp_path / "none.parm")
    with pytest.raises(ConfigError, match="expected 'ardupilot' or 'px4'"):
        audit({}, "inav")


@pytest.mark.parametrize("flavor", ["ardupilot", "px4"])
def test_fetch_params_over_mavlink(flavor):
    with MockAutopilot("udpin:127.0.0.1:0", flavor=flavor) as ap:
        params, _ = fetch_params(ap.connect_url, timeout_s=5.0)
    assert params == pytest.approx(DEFAULT_PARAMS[flavor])


def test_fetch_params_times_out_with_a_clear_error():
    with pytest.raises(LinkError, match="no autopilot HEARTBEAT within 1 s"):
        fetch_params("udpout:127.0.0.1:9", timeout_s=1.0)


def test_audit_verb_live_then_fixed(capsys, tmp_path):
    with MockAutopilot("udpin:127.0.0.1:0", flavor="ardupilot") as ap:
        assert main(["audit", "--mavlink", ap.connect_url, "--timeout-s", "5"]) == 1
        out = capsys.readouterr().out
        assert "ardupilot:" in out and "blocker  VISO_TYPE" in out
    fixed = DEFAULT_PARAMS["ardupilot"] | read_param_file(PARAMS / "aim_mav_ardupilot.parm")
    with MockAutopilot("tcpin:127.0.0.1:0", flavor="ardupilot", params=fixed) as ap:
        assert main(["audit", "--mavlink", ap.connect_url, "--flavor", "ardupilot", "--json"]) == 0
        findings = json.loads(capsys.readouterr().out)
        assert all(f["severity"] == "ok" for f in findings)


def test_audit_verb_errors(capsys):
    assert main(["audit", "--params", str(PARAMS / "aim_mav_px4.params")]) == 2
    assert "--params needs --flavor" in capsys.readouterr().err
    assert main(["audit", "--mavlink", "bogus:1:2"]) == 2
    assert "unknown scheme 'bogus'" in capsys.readouterr().err


def test_mock_autopilot_verb_writes_report(tmp_path, capsys):
    rep = tmp_path / "r.json"
    assert main(["mock-autopilot", "--listen", "udpin:127.0.0.1:0", "--flavor", "px4", "--duration-s", "0.3",
                 "--report", str(rep)]) == 0
    d = json.loads(rep.read_text())
    assert d["flavor"] == "px4" and d["n_accepted"] == 0 and d["n_rejected"] == 0
    assert "accepted 0, rejected 0" in capsys.readouterr().out
