"""rvdock.Agent: flown in a CW plant written here, its navigation guard, and its argument errors."""

import math

import numpy as np
import pytest

import rvdock

MU = 3.986004418e14


def hat(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def so3_exp(phi):
    th = np.linalg.norm(phi)
    k = hat(phi)
    if th < 1e-12:
        return np.eye(3) + k
    return np.eye(3) + math.sin(th) / th * k + (1 - math.cos(th)) / th**2 * (k @ k)


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def lvlh_of_elements(o):
    """R_OI (ECI → LVLH) at the epoch from the scenario's [orbit] (degrees), by hand."""
    a, e = o["semi_major_axis_m"], o["eccentricity"]
    i, raan = math.radians(o["inclination_deg"]), math.radians(o["raan_deg"])
    w, nu = math.radians(o["arg_periapsis_deg"]), math.radians(o["true_anomaly_deg"])
    p = a * (1 - e * e)
    r_pf = p / (1 + e * math.cos(nu)) * np.array([math.cos(nu), math.sin(nu), 0.0])
    v_pf = math.sqrt(MU / p) * np.array([-math.sin(nu), e + math.cos(nu), 0.0])
    rx = np.array([[1, 0, 0], [0, math.cos(i), -math.sin(i)], [0, math.sin(i), math.cos(i)]])
    q = rot_z(raan) @ rx @ rot_z(w)
    r, v = q @ r_pf, q @ v_pf
    x = r / np.linalg.norm(r)
    z = np.cross(r, v) / np.linalg.norm(np.cross(r, v))
    return np.vstack([x, np.cross(z, x), z])


def quat_to_matrix(w, x, y, z):
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])


class CwPlant:
    """One servicer about a target on a circular orbit: CW translation (paper eq. 1), the paper's
    attitude J ω̇ = τ − ω × L, a target at a constant body rate. RK4, force held in LVLH."""

    def __init__(self, sc):
        s, d, t = sc["servicers[0]"], sc["servicer_defaults"], sc["target"]
        self.n = math.sqrt(MU / sc["orbit.semi_major_axis_m"] ** 3)
        self.r_oi0 = lvlh_of_elements(sc["orbit"])
        self.m = d["mass_kg"]
        self.j = np.diag(d["inertia_kgm2"])
        self.l = np.array(d["angular_momentum"])
        self.r, self.v = np.array(s["initial_position_m"]), np.array(s["initial_velocity_mps"])
        self.att = so3_exp(np.array(s["initial_rotation_vector_rad"]))
        self.w = np.array(s["initial_angular_velocity_radps"])
        self.att_d0 = so3_exp(np.array(t["initial_rotation_vector_rad"]))
        self.w_d = np.array(t["angular_velocity_radps"])
        self.t = 0.0

    def r_oi(self):
        return rot_z(-self.n * self.t) @ self.r_oi0

    def target_attitude(self):
        return self.att_d0 @ so3_exp(self.w_d * self.t)

    def measure(self):
        return rvdock.Measurements(
            position_m=self.r, velocity_mps=self.v, attitude=self.att, angular_velocity_radps=self.w,
            target_attitude=self.target_attitude(), target_angular_velocity_radps=self.w_d,
            target_angular_acceleration_radps2=np.zeros(3), lvlh_r_oi=self.r_oi(),
            lvlh_omega_radps=np.array([0.0, 0.0, self.n]), lvlh_omega_dot_radps2=np.zeros(3))

    def step(self, f, tau, h):
        a = self.r_oi() @ (self.att @ f) / self.m
        n = self.n

        def rhs(x):
            r, v = x[:3], x[3:]
            acc = np.array([3 * n * n * r[0] + 2 * n * v[1], -2 * n * v[0], -n * n * r[2]]) + a
            return np.concatenate([v, acc])

        x = np.concatenate([self.r, self.v])
        k1 = rhs(x)
        k2 = rhs(x + 0.5 * h * k1)
        k3 = rhs(x + 0.5 * h * k2)
        k4 = rhs(x + h * k3)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        self.r, self.v = x[:3], x[3:]

        def wdot(w):
            return np.linalg.solve(self.j, tau - np.cross(w, self.l))

        w0 = self.w
        q1 = wdot(w0)
        q2 = wdot(w0 + 0.5 * h * q1)
        q3 = wdot(w0 + 0.5 * h * q2)
        q4 = wdot(w0 + h * q3)
        w1 = w0 + h / 6 * (q1 + 2 * q2 + 2 * q3 + q4)
        self.att = self.att @ so3_exp(0.5 * (w0 + w1) * h)
        self.w = w1
        self.t += h

    def docking_error(self, port):
        r_ot = self.r_oi() @ self.target_attitude()
        w = r_ot @ self.w_d - np.array([0.0, 0.0, self.n])
        r_d = r_ot @ port
        return np.linalg.norm(self.r - r_d), np.linalg.norm(self.v - np.cross(w, r_d))


def one_servicer():
    sc = rvdock.Scenario.paper()
    sc["servicers"] = sc["servicers"][:1]
    sc["obstacles"] = []
    sc["sim.truth"] = "cw"
    sc["orbit.eccentricity"] = 0.0
    return sc


def test_agent_docks_in_a_hand_written_cw_plant():
    """The Agent flies a plant written here to its port, as rvdock's own CW run does."""
    sc = one_servicer()
    plant = CwPlant(sc)
    ref = rvdock.run(sc)
    # The LVLH frame computed here agrees with rvdock's (target.csv's R_OI at t = 0).
    tg = ref.target
    r_oi = quat_to_matrix(tg["r_oi_qw"][0], tg["r_oi_qx"][0], tg["r_oi_qy"][0], tg["r_oi_qz"][0])
    np.testing.assert_allclose(r_oi, plant.r_oi0, atol=1e-12)

    agent = rvdock.Agent(sc, 1)
    assert agent.neighbour_ids == []
    h, substeps = agent.control_dt_s, agent.substeps
    ticks = round(sc["sim.duration_s"] / h)
    positions = []
    for k in range(ticks + 1):
        t = k * h
        assert agent.sense(t, plant.measure()) == "measured"
        if k % substeps == 0:
            report = agent.plan(t)
            assert report["planned"] and report["state"].startswith("solved"), report
            positions.append(plant.r.copy())
        c = agent.command()
        f = np.clip(c.force_body_n, -agent.max_force_n, agent.max_force_n)
        tau = np.clip(c.torque_body_nm, -agent.max_torque_nm, agent.max_torque_nm)
        agent.applied(f, tau, h)
        if k < ticks:
            plant.step(f, tau, h)
    dr, dv = plant.docking_error(agent.docking_port_m)
    tol = sc["success"]
    assert dr < tol["position_tol_m"] and dv < tol["velocity_tol_mps"]
    assert ref.summary["docked_all"]
    # The same closed loop as rvdock's own CW run, up to the two plants' integrators.
    want = np.column_stack([ref.trajectory[c] for c in ("x_m", "y_m", "z_m")])
    diff = np.max(np.linalg.norm(np.array(positions) - want, axis=1))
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
