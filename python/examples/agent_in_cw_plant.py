#!/usr/bin/env python3
"""Fly one rvdock Agent as flight software in a plant written here, with nothing of rvdock's.

The Python counterpart of ``crates/rvdock/examples/embed_agent.rs``. The plant is the
Clohessy–Wiltshire relative translation of one servicer about a target on a circular orbit
(paper eq. (1), RK4 with the thrust held in LVLH over a step), the servicer's attitude
``Ṙ = R ω^×``, ``J ω̇ = τ − ω × L`` (eq. (3)–(4), RK4 on ω and the midpoint rate on SO(3)), and the
target tumbling at a constant body rate. The agent is servicer 1 of the paper scenario, alone.
Every 10 ms the loop hands it its measurements; every 100 ms it also runs its MPC; its command
is saturated at the thrusters' rating and applied.

    python python/examples/agent_in_cw_plant.py
"""

from __future__ import annotations

import math
import time

import numpy as np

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
    """One servicer about a target on a circular orbit: CW translation (paper eq. (1)), the paper's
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

    def sensors(self) -> dict:
        """What perfect sensors read now: the keyword arguments of ``rvdock.Measurements``."""
        return dict(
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


def one_servicer() -> rvdock.Scenario:
    """The paper scenario with servicer 1 alone, no obstacles, on a circular orbit, CW truth."""
    sc = rvdock.Scenario.paper()
    sc["servicers"] = sc["servicers"][:1]
    sc["obstacles"] = []
    sc["sim.truth"] = "cw"
    sc["orbit.eccentricity"] = 0.0
    return sc


def fly(sc: rvdock.Scenario, timings: dict[str, list[float]] | None = None) -> dict:
    """Fly servicer 1 of ``sc`` in a ``CwPlant`` for the scenario's duration.

    Returns the plant's position at every MPC tick, the final docking errors and the MPC
    reports. With ``timings``, the wall time of each agent call is appended to
    ``timings["sense"]`` (building the Measurements included), ``["plan"]``, ``["command"]``
    and ``["applied"]``.
    """
    plant = CwPlant(sc)
    agent = rvdock.Agent(sc, sc.servicer_ids[0])
    h, substeps = agent.control_dt_s, agent.substeps
    ticks = round(sc["sim.duration_s"] / h)
    clock = time.perf_counter
    positions, reports, nav = [], [], []
    for k in range(ticks + 1):
        t = k * h
        values = plant.sensors()
        t0 = clock()
        nav.append(agent.sense(t, rvdock.Measurements(**values)))
        t1 = clock()
        if k % substeps == 0:
            reports.append(agent.plan(t))
            positions.append(plant.r.copy())
        t2 = clock()
        c = agent.command()
        f, tau = c.force_body_n, c.torque_body_nm
        t3 = clock()
        f = np.clip(f, -agent.max_force_n, agent.max_force_n)
        tau = np.clip(tau, -agent.max_torque_nm, agent.max_torque_nm)
        t4 = clock()
        agent.applied(f, tau, h)
        t5 = clock()
        if timings is not None:
            timings.setdefault("sense", []).append(t1 - t0)
            if k % substeps == 0:
                timings.setdefault("plan", []).append(t2 - t1)
            timings.setdefault("command", []).append(t3 - t2)
            timings.setdefault("applied", []).append(t5 - t4)
        if k < ticks:
            plant.step(f, tau, h)
    dr, dv = plant.docking_error(agent.docking_port_m)
    return {
        "positions_m": np.array(positions),
        "position_error_m": dr,
        "velocity_error_mps": dv,
        "reports": reports,
        "nav": nav,
        "plant": plant,
    }


if __name__ == "__main__":
    sc = one_servicer()
    out = fly(sc)
    print(f"after {sc['sim.duration_s']:.0f} s: position error {out['position_error_m'] * 1e3:.1f} mm, "
          f"velocity error {out['velocity_error_mps'] * 1e3:.1f} mm/s")
