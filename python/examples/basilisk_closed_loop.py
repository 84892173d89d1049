#!/usr/bin/env python3
"""rvdock's servicer flight software flown in Basilisk: three Agents dock with a tumbling target.

Basilisk (``pip install bsk``) is the truth. The target and the three servicers of the paper
scenario are ``spacecraft.Spacecraft`` objects under Earth's point-mass gravity
(``gravBodyFactory.createEarth()`` with rvdock's μ = 3.986004418e14 m³/s²) on the paper's
orbit, integrated by Basilisk's RK4 at the scenario's control step (10 ms). rvdock's
``Agent``s are the flight software: every 10 ms each one gets its measurements, every 100 ms
the three exchange their state messages and run their MPCs, and each one's body force and
torque, saturated at the thrusters' rating, are applied by an ``extForceTorque`` effector over
the next step. The agents see only the measurements (here: perfect sensors, read from
Basilisk's state messages) and each other's messages; never Basilisk.

Modelling choices (the paper's model in Basilisk's terms):

- **Target tumble.** The paper prescribes a constant body rate ``ω_d``. Here the target
  spins torque-free with an isotropic inertia (``J_T = 1000 I`` kg m²): Euler's equations then
  give ``ω̇_d = −J_T⁻¹ (ω_d × J_T ω_d) = 0``, the paper's constant body rate, integrated by
  Basilisk itself. The agents are told ``ω̇_d = −J_T⁻¹(ω_d × J_T ω_d)`` of the measured rate.
- **The servicers' constant momentum L** (``--attitude-model``). The paper's attitude model is
  ``J ω̇ = τ − ω × L`` with a constant body momentum ``L`` (Table 1; rvdock's own truth uses it
  as it is). Basilisk's hub is a rigid body, ``J ω̇ = τ − ω × J ω``. Three ways to meet:

  - ``wheel`` (the default, the physical one): each servicer carries one reaction wheel
    (``reactionWheelStateEffector``, balanced, 0.05 kg m², no motor torque) along ``L``
    spun to ``|L|``, so that ``J ω̇ = τ − ω × (J ω + L)``. The truth then holds the gyroscopic
    ``ω × J ω`` that the paper's model leaves out (about 1 N m: ``J`` is nearly isotropic);
  - ``rigid``: the bare rigid body, ``J ω̇ = τ − ω × J ω``;
  - ``paper``: the paper's model integrated by Basilisk: the torque applied each step is the
    command plus ``ω × J ω − ω × L`` at the step's start (held), which turns Basilisk's
    gyroscopic term into the paper's. This checks the embedding (frames, timing, actuation)
    against rvdock's own run.

- **Frames.** rvdock's relative state is the servicer's position in the target's LVLH frame
  and its derivative in that rotating frame: exactly Basilisk's
  ``orbitalMotion.rv2hill(r_T, v_T, r_S, v_S)``; ``R_OI`` is ``orbitalMotion.hillFrame`` and
  the frame's rate ``ω_O = [0, 0, |h|/r²]`` with ``ω̇_O = [0, 0, −2 |h| (r·v)/r⁴]`` (point-mass
  gravity). Attitudes are body → ECI, ``R = [BN]ᵀ`` with ``[BN] = MRP2C(σ_BN)``; rates are
  Basilisk's ``ω_BN_B``.

The run is then compared with rvdock's own run of the same scenario (``rvdock.run``): the
convergence times (same definition as ``summary.json``: the earliest MPC-grid time after which
the true error stays within ``[success]``), the minimum servicer separation (every control
step), and the largest difference of a servicer's LVLH position between the two truths.

    python python/examples/basilisk_closed_loop.py [--attitude-model wheel|rigid|paper]
        [--duration 40] [--json FIGURES.json]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from typing import Any

import numpy as np

import rvdock

MU_M3PS2 = 3.986004418e14  # rvdock's μ (rvdock::math::MU_EARTH_M3PS2); Basilisk's default is 3.98600436e14
TARGET_INERTIA_KGM2 = 1000.0  # isotropic: torque-free rotation at a constant body rate
WHEEL_JS_KGM2 = 0.05  # spin inertia of the momentum wheel that stores L
ATTITUDE_MODELS = ("wheel", "rigid", "paper")


def hat(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def so3_exp(phi: np.ndarray) -> np.ndarray:
    """``exp(φ^×)`` (Rodrigues), the rotation of rvdock's rotation vectors."""
    th = float(np.linalg.norm(phi))
    k = hat(phi)
    if th < 1e-12:
        return np.eye(3) + k
    return np.eye(3) + math.sin(th) / th * k + (1.0 - math.cos(th)) / th**2 * (k @ k)


def rotation_angle(r: np.ndarray) -> float:
    """``‖log R‖``."""
    c = (np.trace(r) - 1.0) / 2.0
    return math.acos(max(-1.0, min(1.0, c)))


def inertia(spec: Any) -> np.ndarray:
    a = np.asarray(spec, dtype=float)
    return np.diag(a) if a.shape == (3,) else a


def servicer_bodies(sc: rvdock.Scenario) -> list[dict[str, Any]]:
    """Each servicer's physical data from the scenario ([servicer_defaults] with overrides)."""
    d = sc["servicer_defaults"]
    out = []
    for i, s in enumerate(sc["servicers"]):
        out.append(
            {
                "id": sc.servicer_ids[i],
                "mass_kg": s.get("mass_kg", d["mass_kg"]),
                "inertia_kgm2": inertia(s.get("inertia_kgm2", d["inertia_kgm2"])),
                "angular_momentum": np.asarray(s.get("angular_momentum", d["angular_momentum"])),
                "r0_m": np.asarray(s["initial_position_m"], dtype=float),
                "v0_mps": np.asarray(s["initial_velocity_mps"], dtype=float),
                "phi0_rad": np.asarray(s["initial_rotation_vector_rad"], dtype=float),
                "w0_radps": np.asarray(s["initial_angular_velocity_radps"], dtype=float),
                "port_m": np.asarray(s["docking_port_m"], dtype=float),
            }
        )
    return out


def convergence_time(times: np.ndarray, err: np.ndarray, tol: float) -> float | None:
    """The earliest sample time after which ``err ≤ tol`` to the end (``summary.json``'s rule)."""
    t = None
    for k in range(len(err) - 1, -1, -1):
        if np.isfinite(err[k]) and err[k] <= tol:
            t = round(times[k] * 1e9) / 1e9
        else:
            break
    return t


class BasiliskTruth:
    """The target and the servicers as Basilisk spacecraft, stepped one control step at a time."""

    def __init__(
        self,
        sc: rvdock.Scenario,
        bodies: list[dict[str, Any]],
        dt_s: float,
        attitude_model: str = "wheel",
    ):
        if attitude_model not in ATTITUDE_MODELS:
            raise ValueError(f"attitude_model: expected one of {ATTITUDE_MODELS}, got {attitude_model!r}")
        self.attitude_model = attitude_model
        self.bodies = bodies
        from Basilisk.architecture import messaging
        from Basilisk.simulation import extForceTorque, reactionWheelStateEffector, spacecraft
        from Basilisk.utilities import RigidBodyKinematics as rbk
        from Basilisk.utilities import SimulationBaseClass, macros, orbitalMotion
        from Basilisk.utilities import simIncludeGravBody, simIncludeRW

        self.rbk, self.om, self.macros = rbk, orbitalMotion, macros
        self.dt_s = dt_s
        self.k = 0
        self.sim = SimulationBaseClass.SimBaseClass()
        proc = self.sim.CreateNewProcess("dynamics")
        proc.addTask(self.sim.CreateNewTask("step", macros.sec2nano(dt_s)))
        grav = simIncludeGravBody.gravBodyFactory()
        earth = grav.createEarth()
        earth.isCentralBody = True
        earth.mu = MU_M3PS2

        o = sc["orbit"]
        oe = orbitalMotion.ClassicElements()
        oe.a, oe.e = o["semi_major_axis_m"], o["eccentricity"]
        oe.i, oe.Omega = math.radians(o["inclination_deg"]), math.radians(o["raan_deg"])
        oe.omega, oe.f = math.radians(o["arg_periapsis_deg"]), math.radians(o["true_anomaly_deg"])
        r_t, v_t = orbitalMotion.elem2rv(MU_M3PS2, oe)
        r_t, v_t = np.asarray(r_t, dtype=float), np.asarray(v_t, dtype=float)

        def craft(name, mass, j, r, v, bn, w):
            s = spacecraft.Spacecraft()
            s.ModelTag = name
            s.hub.mHub = float(mass)
            s.hub.IHubPntBc_B = np.asarray(j, dtype=float).tolist()
            s.hub.r_BcB_B = [[0.0], [0.0], [0.0]]
            s.hub.r_CN_NInit = np.asarray(r).reshape(3, 1).tolist()
            s.hub.v_CN_NInit = np.asarray(v).reshape(3, 1).tolist()
            s.hub.sigma_BNInit = np.asarray(rbk.C2MRP(bn)).reshape(3, 1).tolist()
            s.hub.omega_BN_BInit = np.asarray(w).reshape(3, 1).tolist()
            grav.addBodiesTo(s)
            return s

        tgt = sc["target"]
        self.target_inertia = TARGET_INERTIA_KGM2 * np.eye(3)
        self.target = craft(
            "target",
            1000.0,
            self.target_inertia,
            r_t,
            v_t,
            so3_exp(np.asarray(tgt["initial_rotation_vector_rad"])).T,
            np.asarray(tgt["angular_velocity_radps"], dtype=float),
        )
        self.sim.AddModelToTask("step", self.target)

        self.servicers, self.thrusters, self.wheels = [], [], []
        for b in bodies:
            r_s, v_s = orbitalMotion.hill2rv(r_t, v_t, b["r0_m"], b["v0_mps"])
            s = craft(
                f"servicer{b['id']}",
                b["mass_kg"],
                b["inertia_kgm2"],
                r_s,
                v_s,
                so3_exp(b["phi0_rad"]).T,
                b["w0_radps"],
            )
            big_l = b["angular_momentum"]
            if attitude_model == "wheel" and np.linalg.norm(big_l) > 0.0:
                factory = simIncludeRW.rwFactory()
                omega_radps = float(np.linalg.norm(big_l)) / WHEEL_JS_KGM2
                factory.create(
                    "custom",
                    (big_l / np.linalg.norm(big_l)).tolist(),
                    Js=WHEEL_JS_KGM2,
                    Omega=omega_radps * 60.0 / (2.0 * math.pi),  # RPM
                    useMaxTorque=False,
                    RWModel=messaging.BalancedWheels,
                )
                wheel = reactionWheelStateEffector.ReactionWheelStateEffector()
                factory.addToSpacecraft(f"wheel{b['id']}", wheel, s)
                self.sim.AddModelToTask("step", wheel)
                self.wheels.append(wheel)
            ext = extForceTorque.ExtForceTorque()
            ext.ModelTag = f"thrusters{b['id']}"
            s.addDynamicEffector(ext)
            self.sim.AddModelToTask("step", ext)
            self.sim.AddModelToTask("step", s)
            self.servicers.append(s)
            self.thrusters.append(ext)
        self.sim.InitializeSimulation()

    @staticmethod
    def _state(craft) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        # read() hands out the message buffer itself: copy before the next step overwrites it.
        m = craft.scStateOutMsg.read()
        return (
            np.array(m.r_BN_N, dtype=float),
            np.array(m.v_BN_N, dtype=float),
            np.array(m.sigma_BN, dtype=float),
            np.array(m.omega_BN_B, dtype=float),
        )

    def observe(self) -> dict[str, Any]:
        """The truth now, in rvdock's frames."""
        om, rbk = self.om, self.rbk
        r_t, v_t, sig_t, w_t = self._state(self.target)
        h = float(np.linalg.norm(np.cross(r_t, v_t)))
        rn = float(np.linalg.norm(r_t))
        lvlh = {
            "r_oi": np.asarray(om.hillFrame(r_t, v_t), dtype=float),
            "omega": np.array([0.0, 0.0, h / rn**2]),
            "omega_dot": np.array([0.0, 0.0, -2.0 * h * float(r_t @ v_t) / rn**4]),
        }
        j = self.target_inertia
        target = {
            "attitude": np.asarray(rbk.MRP2C(sig_t), dtype=float).T,
            "rate": w_t,
            "accel": np.linalg.solve(j, -np.cross(w_t, j @ w_t)),
        }
        servicers = []
        for s in self.servicers:
            r_s, v_s, sig, w = self._state(s)
            rho, rho_dot = om.rv2hill(r_t, v_t, r_s, v_s)
            servicers.append(
                {
                    "position": np.asarray(rho, dtype=float),
                    "velocity": np.asarray(rho_dot, dtype=float),
                    "attitude": np.asarray(rbk.MRP2C(sig), dtype=float).T,
                    "rate": w,
                }
            )
        return {"lvlh": lvlh, "target": target, "servicers": servicers}

    def step(
        self,
        truth: dict[str, Any],
        forces_body_n: list[np.ndarray],
        torques_body_nm: list[np.ndarray],
    ) -> None:
        """Apply each servicer's body force and torque over one control step from ``truth``
        (the state ``observe`` returned at its start)."""
        for i, (ext, f, tau) in enumerate(zip(self.thrusters, forces_body_n, torques_body_nm)):
            tau = np.asarray(tau, dtype=float)
            if self.attitude_model == "paper":
                # Turn Basilisk's gyroscopic torque −ω × Jω into the paper's −ω × L (held).
                b = self.bodies[i]
                w = truth["servicers"][i]["rate"]
                tau = tau + np.cross(w, b["inertia_kgm2"] @ w) - np.cross(w, b["angular_momentum"])
            ext.extForce_B = np.asarray(f).reshape(3, 1).tolist()
            ext.extTorquePntB_B = tau.reshape(3, 1).tolist()
        self.k += 1
        self.sim.ConfigureStopTime(self.macros.sec2nano(self.k * self.dt_s))
        self.sim.ExecuteSimulation()


def measurements(truth: dict[str, Any], i: int) -> rvdock.Measurements:
    """Servicer ``i``'s perfect sensors."""
    s, tg, lv = truth["servicers"][i], truth["target"], truth["lvlh"]
    return rvdock.Measurements(
        position_m=s["position"],
        velocity_mps=s["velocity"],
        attitude=s["attitude"],
        angular_velocity_radps=s["rate"],
        target_attitude=tg["attitude"],
        target_angular_velocity_radps=tg["rate"],
        target_angular_acceleration_radps2=tg["accel"],
        lvlh_r_oi=lv["r_oi"],
        lvlh_omega_radps=lv["omega"],
        lvlh_omega_dot_radps2=lv["omega_dot"],
    )


def tracking_errors(truth: dict[str, Any], i: int, port_m: np.ndarray) -> tuple[float, ...]:
    """The true ``‖Δr‖, ‖Δṙ‖, ‖Δφ‖, ‖Δω‖`` of servicer ``i`` (design.md, § Tracking error)."""
    s, tg, lv = truth["servicers"][i], truth["target"], truth["lvlh"]
    r_ot = lv["r_oi"] @ tg["attitude"]
    r_d = r_ot @ port_m
    w = r_ot @ tg["rate"] - lv["omega"]
    v_d = np.cross(w, r_d)
    return (
        float(np.linalg.norm(s["position"] - r_d)),
        float(np.linalg.norm(s["velocity"] - v_d)),
        rotation_angle(s["attitude"] @ tg["attitude"].T),
        float(np.linalg.norm(s["rate"] - tg["rate"])),
    )


def fly(sc: rvdock.Scenario, attitude_model: str = "wheel") -> dict[str, Any]:
    """Fly the scenario's servicers with rvdock Agents in Basilisk; the figures of the run."""
    bodies = servicer_bodies(sc)
    agents = [rvdock.Agent(sc, b["id"]) for b in bodies]
    dt = agents[0].control_dt_s
    substeps = agents[0].substeps
    ticks = int(round(sc["sim.duration_s"] / dt))
    truth_sim = BasiliskTruth(sc, bodies, dt, attitude_model)
    n = len(agents)
    times, positions, attitudes, errors = [], [], [], []
    min_sep = math.inf
    wall0 = time.perf_counter()
    fsw_s = 0.0
    for k in range(ticks + 1):
        t = k * dt
        truth = truth_sim.observe()
        for i1 in range(n):
            for i2 in range(i1 + 1, n):
                d = truth["servicers"][i1]["position"] - truth["servicers"][i2]["position"]
                min_sep = min(min_sep, float(np.linalg.norm(d)))
        t0 = time.perf_counter()
        for i, agent in enumerate(agents):
            agent.sense(t, measurements(truth, i))
        mpc_tick = k % substeps == 0
        if mpc_tick:
            messages = {agent.id: agent.state_message() for agent in agents}
            for agent in agents:
                agent.plan(t, {j: m for j, m in messages.items() if j != agent.id})
        forces, torques = [], []
        for agent in agents:
            c = agent.command()
            f = np.clip(c.force_body_n, -agent.max_force_n, agent.max_force_n)
            tau = np.clip(c.torque_body_nm, -agent.max_torque_nm, agent.max_torque_nm)
            agent.applied(f, tau, dt)
            forces.append(f)
            torques.append(tau)
        fsw_s += time.perf_counter() - t0
        if mpc_tick:
            times.append(t)
            positions.append([s["position"] for s in truth["servicers"]])
            attitudes.append([s["attitude"] for s in truth["servicers"]])
            errors.append([tracking_errors(truth, i, bodies[i]["port_m"]) for i in range(n)])
        if k < ticks:
            truth_sim.step(truth, forces, torques)
    wall_s = time.perf_counter() - wall0

    times_a = np.array(times)
    err = np.array(errors)  # (samples, servicers, 4)
    tol = sc["success"]
    tols = [
        tol["position_tol_m"],
        tol["velocity_tol_mps"],
        tol["attitude_tol_rad"],
        tol["angular_velocity_tol_radps"],
    ]
    duration = sc["sim.duration_s"]
    servicers = []
    for i, b in enumerate(bodies):
        conv = [convergence_time(times_a, err[:, i, q], tols[q]) for q in range(4)]
        docked = all(c is not None and c <= duration - 2.0 + 1e-9 for c in conv)
        servicers.append(
            {
                "id": b["id"],
                "docked": docked,
                "t_pos_conv_s": conv[0],
                "t_vel_conv_s": conv[1],
                "t_att_conv_s": conv[2],
                "t_angvel_conv_s": conv[3],
                "final_pos_err_m": float(err[-1, i, 0]),
                "final_vel_err_mps": float(err[-1, i, 1]),
                "final_att_err_rad": float(err[-1, i, 2]),
                "final_angvel_err_radps": float(err[-1, i, 3]),
                "reached_port": conv[0] is not None and conv[1] is not None,
            }
        )
    return {
        "servicers": servicers,
        "docked_all": all(s["docked"] for s in servicers),
        "min_servicer_separation_m": min_sep,
        "times_s": times_a,
        "positions_m": np.array(positions),  # (samples, servicers, 3)
        "attitudes": np.array(attitudes),  # (samples, servicers, 3, 3), body → ECI
        "wall_s": wall_s,
        "flight_software_s": fsw_s,
        "control_steps": ticks,
    }


def compare(sc: rvdock.Scenario, bsk: dict[str, Any]) -> dict[str, Any]:
    """Basilisk's closed loop against rvdock's own run of the same scenario."""
    rv = rvdock.run(sc)
    s = rv.summary
    tr = rv.trajectory
    ids = sc.servicer_ids
    pos_rv = np.stack(
        [np.column_stack([tr[c][tr["id"] == i] for c in ("x_m", "y_m", "z_m")]) for i in ids],
        axis=1,
    )
    t_rv = tr["t_s"][tr["id"] == ids[0]]
    if pos_rv.shape != bsk["positions_m"].shape or np.max(np.abs(t_rv - bsk["times_s"])) > 1e-9:
        raise RuntimeError("the two runs are not sampled at the same MPC ticks")
    diff = np.linalg.norm(pos_rv - bsk["positions_m"], axis=2)
    worst = np.unravel_index(int(np.argmax(diff)), diff.shape)
    att_diff = 0.0
    for n, i in enumerate(ids):
        sel = tr["id"] == i
        phi = np.column_stack([tr[c][sel] for c in ("phi_x_rad", "phi_y_rad", "phi_z_rad")])
        for k in range(len(phi)):
            att_diff = max(att_diff, rotation_angle(so3_exp(phi[k]).T @ bsk["attitudes"][k, n]))
    keys = ("t_pos_conv_s", "t_vel_conv_s", "t_att_conv_s", "t_angvel_conv_s")
    rows = []
    for b, r in zip(bsk["servicers"], s["servicers"]):
        rows.append(
            {
                "id": b["id"],
                "basilisk": {k: b[k] for k in keys},
                "rvdock": {k: r[k] for k in keys},
                "docked": {"basilisk": b["docked"], "rvdock": r["docked"]},
                "final_errors": {
                    "basilisk": [b["final_pos_err_m"], b["final_vel_err_mps"], b["final_att_err_rad"],
                                 b["final_angvel_err_radps"]],
                    "rvdock": [r["final_pos_err_m"], r["final_vel_err_mps"], r["final_att_err_rad"],
                               r["final_angvel_err_radps"]],
                },
            }
        )
    return {
        "servicers": rows,
        "docked_all": {"basilisk": bsk["docked_all"], "rvdock": s["docked_all"]},
        "reached_ports": all(b["reached_port"] for b in bsk["servicers"]),
        "min_servicer_separation_m": {
            "basilisk": bsk["min_servicer_separation_m"],
            "rvdock": s["min_servicer_separation_m"],
        },
        "max_position_difference_m": float(diff[worst]),
        "max_attitude_difference_rad": att_diff,
        "max_position_difference_at": {"t_s": float(bsk["times_s"][worst[0]]), "id": ids[worst[1]]},
        "basilisk_wall_s": bsk["wall_s"],
        "flight_software_s": bsk["flight_software_s"],
        "control_steps": bsk["control_steps"],
    }


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario", nargs="?", help="scenario TOML (default: the paper scenario)")
    p.add_argument("--duration", type=float, help="override sim.duration_s (s)")
    p.add_argument("--json", help="write the comparison figures to this file")
    p.add_argument("--attitude-model", choices=ATTITUDE_MODELS, default="wheel",
                   help="the servicers' attitude truth (see the module docstring)")
    a = p.parse_args(argv)
    sc = rvdock.Scenario.from_toml(a.scenario) if a.scenario else rvdock.Scenario.paper()
    if a.duration is not None:
        sc["sim.duration_s"] = a.duration
    if sc["sim.truth"] != "nonlinear" or sc["orbit.j2"] or sc["target.motion"] != "prescribed":
        print("this example models the nonlinear point-mass truth with a prescribed tumble", file=sys.stderr)
        return 2
    if np.linalg.norm(sc["target.angular_acceleration_radps2"]) > 0.0:
        print("a torque-free isotropic target cannot follow a non-zero prescribed ω̇_d", file=sys.stderr)
        return 2
    bsk = fly(sc, a.attitude_model)
    c = compare(sc, bsk)
    print(f"scenario {sc.name}: Basilisk truth, rvdock agents; {c['control_steps']} control steps "
          f"in {c['basilisk_wall_s']:.1f} s ({c['flight_software_s']:.1f} s in the agents)")
    for r in c["servicers"]:
        fmt = lambda v: "never" if v is None else f"{v:.1f}"  # noqa: E731
        b, v = r["basilisk"], r["rvdock"]
        print(f"  servicer {r['id']}: docked {r['docked']['basilisk']} (rvdock {r['docked']['rvdock']}); "
              + ", ".join(f"{k[2:-7]} {fmt(b[k])} s (rvdock {fmt(v[k])})" for k in b))
        e, ev = r["final_errors"]["basilisk"], r["final_errors"]["rvdock"]
        print(f"    final errors {e[0] * 1e3:.1f} mm, {e[1] * 1e3:.1f} mm/s, {math.degrees(e[2]):.2f} deg, "
              f"{e[3]:.4f} rad/s (rvdock {ev[0] * 1e3:.1f} mm, {ev[1] * 1e3:.1f} mm/s, "
              f"{math.degrees(ev[2]):.2f} deg, {ev[3]:.4f} rad/s)")
    m = c["min_servicer_separation_m"]
    print(f"  min servicer separation {m['basilisk']:.4f} m (rvdock {m['rvdock']:.4f} m)")
    at = c["max_position_difference_at"]
    print(f"  largest position difference {c['max_position_difference_m'] * 1e3:.2f} mm "
          f"(servicer {at['id']} at t = {at['t_s']:.1f} s), largest attitude difference "
          f"{math.degrees(c['max_attitude_difference_rad']):.3f} deg")
    if a.json:
        with open(a.json, "w") as f:
            json.dump(c, f, indent=1)
    # Success: every servicer reached its port (position and velocity within [success]); the
    # attitude tolerances depend on the attitude model (see the module docstring).
    return 0 if c["reached_ports"] else 1


if __name__ == "__main__":
    sys.exit(main())
