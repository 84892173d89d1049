"""The Basilisk example: rvdock's agents fly the paper scenario with Basilisk as the truth."""

import importlib.util
import sys

import pytest

from conftest import ROOT

pytest.importorskip("Basilisk", reason="bsk (Basilisk) is not installed: pip install bsk")

import rvdock  # noqa: E402

spec = importlib.util.spec_from_file_location(
    "basilisk_closed_loop", ROOT / "python" / "examples" / "basilisk_closed_loop.py")
example = importlib.util.module_from_spec(spec)
sys.modules["basilisk_closed_loop"] = example
spec.loader.exec_module(example)

KEYS = ("t_pos_conv_s", "t_vel_conv_s", "t_att_conv_s", "t_angvel_conv_s")


@pytest.fixture(scope="module")
def paper():
    return rvdock.Scenario.paper()


def test_paper_attitude_model_reproduces_rvdocks_run(paper):
    """Basilisk integrating the paper's attitude model: the same closed loop as rvdock's truth,
    up to the thrust hold (body-fixed in Basilisk, ECI-fixed in rvdock) and the torque hold."""
    c = example.compare(paper, example.fly(paper, "paper"))
    assert c["docked_all"] == {"basilisk": True, "rvdock": True}
    for s in c["servicers"]:
        for k in KEYS:
            assert abs(s["basilisk"][k] - s["rvdock"][k]) <= 0.2 + 1e-9, (s["id"], k, s)
    m = c["min_servicer_separation_m"]
    assert abs(m["basilisk"] - m["rvdock"]) < 5e-3
    assert c["max_position_difference_m"] < 1e-2
    assert c["max_attitude_difference_rad"] < 0.01


def test_rigid_body_with_momentum_wheel_reaches_the_ports(paper):
    """The physical truth (rigid bodies storing L in a wheel): every servicer reaches its port
    as in rvdock's run; the unmodelled gyroscopic torque ω × Jω leaves an attitude error near
    the 1° tolerance."""
    bsk = example.fly(paper, "wheel")
    c = example.compare(paper, bsk)
    for s, b in zip(c["servicers"], bsk["servicers"]):
        for k in ("t_pos_conv_s", "t_vel_conv_s"):
            assert abs(s["basilisk"][k] - s["rvdock"][k]) <= 0.5, (s["id"], k, s)
        assert b["final_pos_err_m"] < paper["success.position_tol_m"]
        assert b["final_att_err_rad"] < 0.035  # 1.06° when written: the 1° tolerance is missed
    assert c["reached_ports"]
    assert c["min_servicer_separation_m"]["basilisk"] > paper["controller.servicer_safety_distance_m"]
    assert c["max_position_difference_m"] < 2e-2
