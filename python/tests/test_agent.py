"""rvdock.Agent: flown in a CW plant written here, its navigation guard, and its argument errors."""

import importlib.util
import sys

import numpy as np
import pytest

import rvdock
from conftest import ROOT

spec = importlib.util.spec_from_file_location(
    "agent_in_cw_plant", ROOT / "python" / "examples" / "agent_in_cw_plant.py")
cw = importlib.util.module_from_spec(spec)
sys.modules["agent_in_cw_plant"] = cw
spec.loader.exec_module(cw)
so3_exp, lvlh_of_elements, quat_to_matrix = cw.so3_exp, cw.lvlh_of_elements, cw.quat_to_matrix


def test_agent_docks_in_a_hand_written_cw_plant():
    """The Agent flies the plant of examples/agent_in_cw_plant.py to its port, as rvdock's own
    CW run of the same scenario does."""
    sc = cw.one_servicer()
    ref = rvdock.run(sc)
    out = cw.fly(sc)
    # The LVLH frame computed by hand agrees with rvdock's (target.csv's R_OI at t = 0).
    tg = ref.target
    r_oi = quat_to_matrix(tg["r_oi_qw"][0], tg["r_oi_qx"][0], tg["r_oi_qy"][0], tg["r_oi_qz"][0])
    np.testing.assert_allclose(r_oi, out["plant"].r_oi0, atol=1e-12)
    assert set(out["nav"]) == {"measured"}
    assert all(r["planned"] and r["state"].startswith("solved") for r in out["reports"])
    tol = sc["success"]
    assert out["position_error_m"] < tol["position_tol_m"]
    assert out["velocity_error_mps"] < tol["velocity_tol_mps"]
    assert ref.summary["docked_all"]
    # The same closed loop as rvdock's own CW run, up to the two plants' attitude integrators.
    want = np.column_stack([ref.trajectory[c] for c in ("x_m", "y_m", "z_m")])
    diff = np.max(np.linalg.norm(out["positions_m"] - want, axis=1))
    assert diff < 1e-4, diff  # 1.3e-6 m when written


def complete(sc=None):
    """A valid measurement of servicer 1 of the paper at t = 0 (its initial state)."""
    sc = sc or rvdock.Scenario.paper()
    s = sc["servicers[0]"]
    return dict(
        position_m=s["initial_position_m"], velocity_mps=s["initial_velocity_mps"],
        attitude=so3_exp(np.array(s["initial_rotation_vector_rad"])),
        angular_velocity_radps=s["initial_angular_velocity_radps"],
        target_attitude=so3_exp(np.array(sc["target.initial_rotation_vector_rad"])),
        target_angular_velocity_radps=sc["target.angular_velocity_radps"],
        target_angular_acceleration_radps2=[0.0, 0.0, 0.0],
        lvlh_r_oi=lvlh_of_elements(sc["orbit"]),
        lvlh_omega_radps=[0.0, 0.0, 1.1e-3], lvlh_omega_dot_radps2=[0.0, 0.0, 0.0])


def test_navigation_guard():
    a = rvdock.Agent(rvdock.Scenario.paper(), 2)
    assert a.sense(0.0, None) == "lost"
    assert a.state_message() is None
    assert a.plan(0.0)["state"] == "nav_lost"
    np.testing.assert_array_equal(a.command().force_body_n, np.zeros(3))
    m = rvdock.Measurements(**complete())
    assert m.complete
    assert a.sense(0.0, m) == "measured"
    assert a.state_message() is not None
    np.testing.assert_allclose(a.estimate["position_m"], complete()["position_m"])
    a.applied([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], 0.01)
    assert a.sense(0.01, None) == "dead_reckoned"
    partial = dict(complete(), position_m=None)
    assert not rvdock.Measurements(**partial).complete
    assert a.sense(0.02, rvdock.Measurements(**partial)) == "dead_reckoned"
    nan = dict(complete(), velocity_mps=[np.nan, 0.0, 0.0])
    assert a.sense(0.03, rvdock.Measurements(**nan)) == "rejected"
    assert a.nav_status == "rejected"


def test_inbox_by_id_or_by_slot():
    """A dict by sender id and a list in neighbour order are the same inbox."""
    sc = rvdock.Scenario.paper()
    msgs = {}
    for j in (2, 3):
        s = sc[f"servicers[{j - 1}]"]
        msgs[j] = rvdock.StateMessage(s["initial_position_m"], s["initial_velocity_mps"],
                                      s["docking_port_m"], age_s=0.05)
    a, b = rvdock.Agent(sc, 1), rvdock.Agent(sc, 1)
    assert a.neighbour_ids == [2, 3]
    for x in (a, b):
        x.sense(0.0, rvdock.Measurements(**complete(sc)))
    ra = a.plan(0.0, msgs)
    rb = b.plan(0.0, [msgs[2], msgs[3]])
    assert ra["max_neighbour_age_s"] == pytest.approx(0.05)
    assert ra["qp_status"] == "solved" and isinstance(ra["qp_iterations"], int)
    np.testing.assert_array_equal(ra["correction"], rb["correction"])
    np.testing.assert_array_equal(a.command().force_body_n, b.command().force_body_n)
    assert msgs[2].aged(0.1).age_s == pytest.approx(0.15)
    # A message holding a NaN is the link's fault: dropped and counted.
    bad = rvdock.StateMessage([np.nan, 0, 0], [0, 0, 0], [0, 1, 0])
    a.plan(0.1, {2: bad})
    assert a.rejected_messages == 1


def test_argument_errors_name_the_argument():
    sc = rvdock.Scenario.paper()
    with pytest.raises(ValueError, match="id: .*no servicer 4"):
        rvdock.Agent(sc, 4)
    with pytest.raises(TypeError, match="scenario"):
        rvdock.Agent("paper", 1)
    good = complete(sc)
    for name, bad, err in [
        ("position_m", [1.0, 2.0], ValueError),
        ("position_m", "abc", TypeError),
        ("velocity_mps", np.zeros((3, 1)), ValueError),
        ("attitude", np.eye(3) * 2.0, ValueError),
        ("attitude", -np.eye(3), ValueError),
        ("attitude", [1, 2, 3], ValueError),
        ("target_attitude", {"a": 1}, TypeError),
        ("lvlh_omega_radps", [0.0, 0.0], ValueError),
    ]:
        with pytest.raises(err, match=name):
            rvdock.Measurements(**dict(good, **{name: bad}))
    with pytest.raises(ValueError, match="lvlh_r_oi, lvlh_omega_radps"):
        rvdock.Measurements(**dict(good, lvlh_omega_dot_radps2=None))
    with pytest.raises(TypeError):
        rvdock.Measurements(good["position_m"])  # keyword-only
    with pytest.raises(TypeError, match="bogus"):
        rvdock.Measurements(bogus=1.0)
    a = rvdock.Agent(sc, 1)
    with pytest.raises(ValueError, match="t_s"):
        a.sense(float("nan"), rvdock.Measurements(**good))
    with pytest.raises(TypeError, match="measurements"):
        a.sense(0.0, good)
    a.sense(0.0, rvdock.Measurements(**good))
    with pytest.raises(ValueError, match="t_s"):
        a.plan(float("inf"))
    with pytest.raises(ValueError, match="inbox: expected 2 slots"):
        a.plan(0.0, [None])
    with pytest.raises(ValueError, match="inbox: 7 is not a neighbour"):
        a.plan(0.0, {7: None})
    with pytest.raises(TypeError, match=r"inbox\[2\]"):
        a.plan(0.0, {2: "hello"})
    with pytest.raises(TypeError, match="inbox"):
        a.plan(0.0, 5)
    with pytest.raises(ValueError, match="force_body_n"):
        a.applied([np.nan, 0, 0], [0, 0, 0], 0.01)
    with pytest.raises(ValueError, match="torque_body_nm"):
        a.applied([0, 0, 0], [0, 0, 0, 0], 0.01)
    with pytest.raises(ValueError, match="dt_s"):
        a.applied([0, 0, 0], [0, 0, 0], 0.0)
    with pytest.raises(ValueError, match="age_s"):
        rvdock.StateMessage([0, 0, 0], [0, 0, 0], [0, 0, 0], age_s=-1.0)
    # After all these refusals the agent still works.
    assert a.plan(0.0)["planned"]


def test_a_rust_panic_becomes_a_runtime_error():
    from rvdock import _rvdock

    with pytest.raises(RuntimeError, match="internal error in rvdock .*boom.*this is a bug"):
        _rvdock._panic_inside_guard("boom")


def test_a_message_names_the_port_and_the_point_tracked():
    """Without ``aim_m`` the sender tracks its port; with it, the message keeps both."""
    m = rvdock.StateMessage([5, 0, 0], [0, 0, 0], [0, 1, 0])
    np.testing.assert_array_equal(m.aim_m, m.docking_port_m)
    m = rvdock.StateMessage([5, 0, 0], [0, 0, 0], [0, 1, 0], aim_m=[0, 1.6, 0.2])
    np.testing.assert_array_equal(m.docking_port_m, [0, 1, 0])
    np.testing.assert_array_equal(m.aim_m, [0, 1.6, 0.2])
    with pytest.raises(ValueError, match="aim_m"):
        rvdock.StateMessage([0, 0, 0], [0, 0, 0], [0, 1, 0], aim_m=[0, 1])
