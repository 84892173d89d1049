//! `rvdock.Agent`: one servicer's flight software for a simulator written in Python.
//!
//! The wrapper keeps [`rvdock::agent::Agent`]'s decentralization boundary: an agent is built
//! from the scenario's configuration of its servicer (the nominal vehicle, gains, limits,
//! port, obstacle map), and at run time it takes only its own sensors' [`Measurements`], the
//! neighbour messages that reach it, and what its actuators applied. The tick sequence is that
//! of the Rust agent (`rvdock::agent`, § The embedding API):
//!
//! ```text
//! every control tick k (t = k · control_dt_s):
//!     agent.sense(t, Measurements(...))
//!     if k % agent.substeps == 0:                  # an MPC tick
//!         messages = {a.id: a.state_message() for a in agents}   # exchange first
//!         agent.plan(t, {j: m for j, m in messages.items() if j != agent.id})
//!     cmd = agent.command()                        # body force (N) and torque (N m)
//!     (saturate at max_force_n / max_torque_nm, apply over control_dt_s)
//!     agent.applied(force, torque, control_dt_s)
//! ```
//!
//! Sensor values are passed on as the caller gives them: a NaN or an infinity in a
//! measurement or in a neighbour message is a sensor or link fault that the agent's own guard
//! handles (the navigation status is then `"rejected"` and the agent dead-reckons; a bad
//! message is dropped and counted). Arguments of the API itself (times, steps, the applied
//! force and torque) must be finite.

use std::sync::{Mutex, MutexGuard};

use nalgebra::Vector3;
use pyo3::exceptions::{PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};
use rvdock::agent::{Agent, Measurements, MpcReport};
use rvdock::control::NeighbourState;
use rvdock::math::LvlhFrame;
use rvdock::qp::QpStatus;

use crate::convert::{array, array3, finite, matrix3, positive, rotation, vec3};
use crate::guard;
use crate::scenario::PyScenario;

/// An optional 3-vector measurement (`None`: the sensor delivered nothing).
fn opt_vec3(obj: Option<&Bound<'_, PyAny>>, name: &str) -> PyResult<Option<Vector3<f64>>> {
    obj.filter(|o| !o.is_none())
        .map(|o| vec3(o, name, false))
        .transpose()
}

/// An optional attitude measurement.
fn opt_rotation(
    obj: Option<&Bound<'_, PyAny>>,
    name: &str,
) -> PyResult<Option<nalgebra::Rotation3<f64>>> {
    obj.filter(|o| !o.is_none())
        .map(|o| rotation(o, name, false))
        .transpose()
}

/// What one servicer's sensors deliver at one control tick.
///
/// Every field is keyword-only and optional (`None`: that sensor delivered nothing this
/// tick); fields may be added in later versions without breaking a caller. The agent uses a
/// measurement when every field is present and finite, and dead-reckons otherwise.
///
/// Frames: positions and velocities are the servicer's relative state in the target's LVLH
/// frame (x radial, y along-track, z orbit normal), the velocity being the derivative in the
/// rotating frame (as Basilisk's `rv2hill`); attitudes are rotation matrices body → ECI
/// (`R = [BN]ᵀ`); body rates in the own body frame (the target's in the target body frame);
/// the LVLH frame is `R_OI` (ECI → LVLH, `= [HN]`), its rate `ω_O` and `ω̇_O` in LVLH
/// coordinates, given together.
#[pyclass(name = "Measurements", module = "rvdock", frozen)]
#[derive(Clone)]
pub struct PyMeasurements {
    inner: Measurements,
}

#[pymethods]
impl PyMeasurements {
    #[new]
    #[pyo3(signature = (
        *,
        position_m = None,
        velocity_mps = None,
        attitude = None,
        angular_velocity_radps = None,
        target_attitude = None,
        target_angular_velocity_radps = None,
        target_angular_acceleration_radps2 = None,
        lvlh_r_oi = None,
        lvlh_omega_radps = None,
        lvlh_omega_dot_radps2 = None,
    ))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        position_m: Option<&Bound<'_, PyAny>>,
        velocity_mps: Option<&Bound<'_, PyAny>>,
        attitude: Option<&Bound<'_, PyAny>>,
        angular_velocity_radps: Option<&Bound<'_, PyAny>>,
        target_attitude: Option<&Bound<'_, PyAny>>,
        target_angular_velocity_radps: Option<&Bound<'_, PyAny>>,
        target_angular_acceleration_radps2: Option<&Bound<'_, PyAny>>,
        lvlh_r_oi: Option<&Bound<'_, PyAny>>,
        lvlh_omega_radps: Option<&Bound<'_, PyAny>>,
        lvlh_omega_dot_radps2: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let r_oi = opt_rotation(lvlh_r_oi, "lvlh_r_oi")?;
        let w_o = opt_vec3(lvlh_omega_radps, "lvlh_omega_radps")?;
        let w_o_dot = opt_vec3(lvlh_omega_dot_radps2, "lvlh_omega_dot_radps2")?;
        let lvlh = match (r_oi, w_o, w_o_dot) {
            (Some(r_oi), Some(omega_radps), Some(omega_dot_radps2)) => Some(LvlhFrame {
                r_oi,
                omega_radps,
                omega_dot_radps2,
            }),
            (None, None, None) => None,
            _ => {
                return Err(PyValueError::new_err(
                    "lvlh_r_oi, lvlh_omega_radps, lvlh_omega_dot_radps2: give all three (one orbit-knowledge solution) or none",
                ))
            }
        };
        Ok(Self {
            inner: Measurements {
                position_m: opt_vec3(position_m, "position_m")?,
                velocity_mps: opt_vec3(velocity_mps, "velocity_mps")?,
                attitude: opt_rotation(attitude, "attitude")?,
                angular_velocity_radps: opt_vec3(angular_velocity_radps, "angular_velocity_radps")?,
                target_attitude: opt_rotation(target_attitude, "target_attitude")?,
                target_angular_velocity_radps: opt_vec3(
                    target_angular_velocity_radps,
                    "target_angular_velocity_radps",
                )?,
                target_angular_acceleration_radps2: opt_vec3(
                    target_angular_acceleration_radps2,
                    "target_angular_acceleration_radps2",
                )?,
                lvlh,
                // The ages: each sensor's configured latency.
                ..Measurements::default()
            },
        })
    }

    /// Whether every field is present (the agent may still reject a non-finite one).
    #[getter]
    fn complete(&self) -> bool {
        self.inner.solution().is_some()
    }

    /// `r` in LVLH (m).
    #[getter]
    fn position_m<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyAny>> {
        self.inner.position_m.map(|v| array3(py, &v))
    }

    /// `ṙ` in LVLH, rotating-frame derivative (m/s).
    #[getter]
    fn velocity_mps<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyAny>> {
        self.inner.velocity_mps.map(|v| array3(py, &v))
    }

    /// `R`: own body → ECI.
    #[getter]
    fn attitude<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.inner.attitude.map(|r| matrix3(py, &r)).transpose()
    }

    /// `ω` (rad/s, own body).
    #[getter]
    fn angular_velocity_radps<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyAny>> {
        self.inner.angular_velocity_radps.map(|v| array3(py, &v))
    }

    /// `R_d`: target body → ECI.
    #[getter]
    fn target_attitude<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.inner
            .target_attitude
            .map(|r| matrix3(py, &r))
            .transpose()
    }

    /// `ω_d` (rad/s, target body).
    #[getter]
    fn target_angular_velocity_radps<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyAny>> {
        self.inner
            .target_angular_velocity_radps
            .map(|v| array3(py, &v))
    }

    /// `ω̇_d` (rad/s², target body).
    #[getter]
    fn target_angular_acceleration_radps2<'py>(
        &self,
        py: Python<'py>,
    ) -> Option<Bound<'py, PyAny>> {
        self.inner
            .target_angular_acceleration_radps2
            .map(|v| array3(py, &v))
    }

    /// `R_OI`: ECI → LVLH.
    #[getter]
    fn lvlh_r_oi<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.inner.lvlh.map(|l| matrix3(py, &l.r_oi)).transpose()
    }

    /// `ω_O` (rad/s, LVLH).
    #[getter]
    fn lvlh_omega_radps<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyAny>> {
        self.inner.lvlh.map(|l| array3(py, &l.omega_radps))
    }

    /// `ω̇_O` (rad/s², LVLH).
    #[getter]
    fn lvlh_omega_dot_radps2<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyAny>> {
        self.inner.lvlh.map(|l| array3(py, &l.omega_dot_radps2))
    }

    fn __repr__(&self) -> String {
        let m = &self.inner;
        let have = [
            ("position_m", m.position_m.is_some()),
            ("velocity_mps", m.velocity_mps.is_some()),
            ("attitude", m.attitude.is_some()),
            ("angular_velocity_radps", m.angular_velocity_radps.is_some()),
            ("target_attitude", m.target_attitude.is_some()),
            (
                "target_angular_velocity_radps",
                m.target_angular_velocity_radps.is_some(),
            ),
            (
                "target_angular_acceleration_radps2",
                m.target_angular_acceleration_radps2.is_some(),
            ),
            ("lvlh", m.lvlh.is_some()),
        ];
        let names: Vec<&str> = have.iter().filter(|(_, h)| *h).map(|(n, _)| *n).collect();
        format!("Measurements({})", names.join(", "))
    }
}

/// The message a servicer broadcasts to its neighbours: its relative position and velocity
/// (LVLH, as in `Measurements`), its docking port and the point it tracks now (target body;
/// `aim_m` defaults to the port), and the message's age at delivery (s; a link with latency
/// delivers it older).
#[pyclass(name = "StateMessage", module = "rvdock", frozen)]
#[derive(Clone)]
pub struct PyStateMessage {
    inner: NeighbourState,
}

#[pymethods]
impl PyStateMessage {
    #[new]
    #[pyo3(signature = (position_m, velocity_mps, docking_port_m, *, aim_m = None, age_s = 0.0))]
    fn new(
        position_m: &Bound<'_, PyAny>,
        velocity_mps: &Bound<'_, PyAny>,
        docking_port_m: &Bound<'_, PyAny>,
        aim_m: Option<&Bound<'_, PyAny>>,
        age_s: f64,
    ) -> PyResult<Self> {
        if !(age_s.is_finite() && age_s >= 0.0) {
            return Err(PyValueError::new_err(format!(
                "age_s: must be a finite number ≥ 0, got {age_s}"
            )));
        }
        let mut inner = NeighbourState::new(
            vec3(position_m, "position_m", false)?,
            vec3(velocity_mps, "velocity_mps", false)?,
            vec3(docking_port_m, "docking_port_m", false)?,
        );
        if let Some(aim) = aim_m {
            inner = inner.aiming_at(vec3(aim, "aim_m", false)?);
        }
        inner.age_s = age_s;
        Ok(Self { inner })
    }

    /// The same message, `dt_s` older (a link's latency).
    fn aged(&self, dt_s: f64) -> PyResult<Self> {
        let dt = finite("dt_s", dt_s)?;
        if dt < 0.0 {
            return Err(PyValueError::new_err(format!(
                "dt_s: must be ≥ 0, got {dt_s}"
            )));
        }
        let mut inner = self.inner;
        inner.age_s += dt;
        Ok(Self { inner })
    }

    /// `r_j` in LVLH (m), when sent.
    #[getter]
    fn position_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        array3(py, &self.inner.position_m)
    }

    /// `ṙ_j` in LVLH (m/s), when sent.
    #[getter]
    fn velocity_mps<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        array3(py, &self.inner.velocity_mps)
    }

    /// `p_j` in the target body frame (m).
    #[getter]
    fn docking_port_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        array3(py, &self.inner.docking_port_m)
    }

    /// The point of the target body the sender tracks now (m, target body).
    #[getter]
    fn aim_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        array3(py, &self.inner.aim_m)
    }

    /// Time since it was sent (s).
    #[getter]
    fn age_s(&self) -> f64 {
        self.inner.age_s
    }

    fn __repr__(&self) -> String {
        let p = &self.inner.position_m;
        format!(
            "StateMessage(position_m=[{:.4}, {:.4}, {:.4}], age_s={})",
            p.x, p.y, p.z, self.inner.age_s
        )
    }
}

/// The inner-loop command of one control tick, before saturation.
#[pyclass(name = "Command", module = "rvdock", frozen)]
pub struct PyCommand {
    force_body_n: Vector3<f64>,
    torque_body_nm: Vector3<f64>,
    error: Vec<f64>,
}

#[pymethods]
impl PyCommand {
    /// Body force (N).
    #[getter]
    fn force_body_n<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        array3(py, &self.force_body_n)
    }

    /// Body torque (N m).
    #[getter]
    fn torque_body_nm<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        array3(py, &self.torque_body_nm)
    }

    /// The tracking error `[Δr, Δṙ, Δφ, Δω]` (12,) the command was computed from (zero when
    /// the agent is idle).
    #[getter]
    fn error<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        array(py, &self.error)
    }

    fn __repr__(&self) -> String {
        let (f, t) = (&self.force_body_n, &self.torque_body_nm);
        format!(
            "Command(force_body_n=[{:.3}, {:.3}, {:.3}], torque_body_nm=[{:.3}, {:.3}, {:.3}])",
            f.x, f.y, f.z, t.x, t.y, t.z
        )
    }
}

/// One servicer's flight software: navigation guard, dual-loop MPC, holding-radius schedule,
/// neighbour trackers.
///
/// `Agent(scenario, id)` builds servicer `id` (1-based) of `scenario` with what it knows
/// before flight: its nominal vehicle, the shared controller settings, its docking port and
/// the obstacle map. It never sees the truth: it takes `Measurements`, the neighbours'
/// `StateMessage`s and what its actuators applied. See the module docstring for the tick
/// sequence.
#[pyclass(name = "Agent", module = "rvdock")]
pub struct PyAgent {
    /// The agent (behind a mutex: a Python object may be shared between threads).
    agent: Mutex<Agent>,
    id: usize,
    port_m: Vector3<f64>,
    neighbour_ids: Vec<usize>,
    max_force_n: f64,
    max_torque_nm: f64,
    mpc_dt_s: f64,
    control_dt_s: f64,
    substeps: usize,
    /// Set when a call panicked: the agent's state is then unknown.
    broken: Option<String>,
}

impl PyAgent {
    fn check(&self) -> PyResult<()> {
        match &self.broken {
            Some(why) => Err(PyRuntimeError::new_err(format!(
                "agent {}: unusable after an internal error ({why})",
                self.id
            ))),
            None => Ok(()),
        }
    }

    /// The agent, for reading.
    fn agent(&self) -> MutexGuard<'_, Agent> {
        self.agent.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// `f` under the panic guard; a panic leaves the agent unusable.
    fn call<T>(&mut self, what: &str, f: impl FnOnce(&mut Agent) -> T) -> PyResult<T> {
        self.check()?;
        let agent = self.agent.get_mut().unwrap_or_else(|p| p.into_inner());
        let r = guard(what, || f(agent));
        if let Err(e) = &r {
            self.broken = Some(e.to_string());
        }
        r
    }

    /// The inbox of one plan: one slot per neighbour, in `neighbour_ids` order.
    fn inbox(&self, inbox: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<Option<NeighbourState>>> {
        let n = self.neighbour_ids.len();
        let mut slots = vec![None; n];
        let Some(obj) = inbox.filter(|o| !o.is_none()) else {
            return Ok(slots);
        };
        let msg = |x: &Bound<'_, PyAny>, at: &str| -> PyResult<Option<NeighbourState>> {
            if x.is_none() {
                return Ok(None);
            }
            x.cast::<PyStateMessage>()
                .map(|m| Some(m.get().inner))
                .map_err(|_| {
                    PyTypeError::new_err(format!(
                        "inbox{at}: expected a StateMessage or None, got {}",
                        x.get_type()
                            .name()
                            .map(|s| s.to_string())
                            .unwrap_or_default()
                    ))
                })
        };
        if let Ok(d) = obj.cast::<PyDict>() {
            for (k, v) in d.iter() {
                let id: usize = k.extract().map_err(|_| {
                    PyTypeError::new_err("inbox: dict keys must be the senders' servicer ids")
                })?;
                let slot = self
                    .neighbour_ids
                    .iter()
                    .position(|&j| j == id)
                    .ok_or_else(|| {
                        PyValueError::new_err(format!(
                            "inbox: {id} is not a neighbour of servicer {} (neighbours {:?})",
                            self.id, self.neighbour_ids
                        ))
                    })?;
                slots[slot] = msg(&v, &format!("[{id}]"))?;
            }
            return Ok(slots);
        }
        if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
            let items: Vec<Bound<'_, PyAny>> = obj.try_iter()?.collect::<PyResult<_>>()?;
            if items.len() != n {
                return Err(PyValueError::new_err(format!(
                    "inbox: expected {n} slots (one per neighbour, ids {:?}), got {}",
                    self.neighbour_ids,
                    items.len()
                )));
            }
            for (k, x) in items.iter().enumerate() {
                slots[k] = msg(x, &format!("[{k}]"))?;
            }
            return Ok(slots);
        }
        Err(PyTypeError::new_err(
            "inbox: expected a dict {sender id: StateMessage}, a list with one StateMessage or None per neighbour, or None",
        ))
    }
}

/// The backend's status in the report's spelling.
fn qp_status(s: QpStatus) -> &'static str {
    match s {
        QpStatus::Solved => "solved",
        QpStatus::MaxIterations => "max_iterations",
        QpStatus::Infeasible => "infeasible",
        QpStatus::NumericalError => "numerical_error",
    }
}

fn report_dict<'py>(py: Python<'py>, r: &MpcReport) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("state", r.state.as_str())?;
    d.set_item("planned", r.state.planned())?;
    d.set_item("plan_us", r.plan_us)?;
    d.set_item("holding_radius_m", r.holding_radius_m)?;
    d.set_item("drifting_neighbours", r.drifting_neighbours)?;
    d.set_item("max_neighbour_age_s", r.max_neighbour_age_s)?;
    match &r.outcome {
        Some(o) => {
            d.set_item("qp_status", qp_status(o.qp.status))?;
            d.set_item("qp_iterations", o.qp.iterations)?;
            d.set_item("max_slack", o.max_slack)?;
            d.set_item("assembly_us", o.assembly_us)?;
            d.set_item("solve_us", o.solve_us)?;
            d.set_item("correction", array(py, o.correction.as_slice()))?;
        }
        None => {
            for k in [
                "qp_status",
                "qp_iterations",
                "max_slack",
                "assembly_us",
                "solve_us",
                "correction",
            ] {
                d.set_item(k, py.None())?;
            }
        }
    }
    Ok(d)
}

#[pymethods]
impl PyAgent {
    #[new]
    fn new(scenario: PyRef<'_, PyScenario>, id: usize) -> PyResult<Self> {
        let sc = &scenario.inner;
        let ids: Vec<usize> = sc.servicers.iter().map(|s| s.id).collect();
        let index = ids.iter().position(|&j| j == id).ok_or_else(|| {
            PyValueError::new_err(format!(
                "id: scenario {:?} has no servicer {id} (ids {ids:?}, 1-based)",
                sc.name
            ))
        })?;
        let cfg = guard("Agent", || sc.agent_config(index))?
            .map_err(|e| PyValueError::new_err(format!("servicer {id}: {e}")))?;
        let agent = guard("Agent", || Agent::new(cfg))?
            .map_err(|e| PyValueError::new_err(e.to_string()))?;
        let s = &sc.servicers[index];
        Ok(Self {
            id,
            port_m: agent.docking_port_m(),
            agent: Mutex::new(agent),
            neighbour_ids: ids.into_iter().filter(|&j| j != id).collect(),
            max_force_n: s.max_force_n,
            max_torque_nm: s.max_torque_nm,
            mpc_dt_s: sc.sim.mpc_dt_s,
            control_dt_s: sc.sim.integrator_dt_s,
            substeps: sc.sim.substeps,
            broken: None,
        })
    }

    /// Take the measurements of control tick `t_s` (s) (`None`: no sensor delivered
    /// anything) and return the navigation status: `"measured"`, `"dead_reckoned"` (nothing
    /// or an incomplete measurement), `"rejected"` (a non-finite value) or `"lost"` (no
    /// estimate: the agent commands zero and its MPC stays idle).
    #[pyo3(signature = (t_s, measurements))]
    fn sense(
        &mut self,
        t_s: f64,
        measurements: Option<PyRef<'_, PyMeasurements>>,
    ) -> PyResult<&'static str> {
        let t = finite("t_s", t_s)?;
        let m = measurements.map_or_else(Measurements::none, |m| m.inner);
        self.call("Agent.sense", |a| a.sense(t, &m).as_str())
    }

    /// The message to broadcast to every neighbour at an MPC tick (`None` while the
    /// navigation is lost).
    fn state_message(&self) -> PyResult<Option<PyStateMessage>> {
        self.check()?;
        Ok(self
            .agent()
            .state_message()
            .map(|inner| PyStateMessage { inner }))
    }

    /// One MPC tick at `t_s` (s) with the neighbour messages that arrived: `inbox` is a dict
    /// `{sender id: StateMessage}`, or a list with one `StateMessage` or `None` per neighbour
    /// in `neighbour_ids` order, or `None` (nothing arrived). Returns the tick's report: the
    /// MPC state (`"solved"`, …, or `"nav_lost"`), QP figures, `r_hold`, the neighbours it
    /// predicts by free drift, the oldest neighbour state used.
    #[pyo3(signature = (t_s, inbox = None))]
    fn plan<'py>(
        &mut self,
        py: Python<'py>,
        t_s: f64,
        inbox: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let t = finite("t_s", t_s)?;
        let slots = self.inbox(inbox)?;
        let report = self.call("Agent.plan", |a| a.plan(t, &slots))?;
        report_dict(py, &report)
    }

    /// The inner-loop command at this control tick: body force and torque before saturation,
    /// from the current estimate with the correction of the last plan held (zero without an
    /// estimate).
    fn command(&mut self) -> PyResult<PyCommand> {
        let c = self.call("Agent.command", |a| a.command())?;
        Ok(PyCommand {
            force_body_n: c.force_body_n,
            torque_body_nm: c.torque_body_nm,
            error: c.error.as_slice().to_vec(),
        })
    }

    /// What the actuators applied over the next `dt_s` (s): body force (N) and torque (N m)
    /// after saturation. The navigation dead-reckons with it.
    fn applied(
        &mut self,
        force_body_n: &Bound<'_, PyAny>,
        torque_body_nm: &Bound<'_, PyAny>,
        dt_s: f64,
    ) -> PyResult<()> {
        let f = vec3(force_body_n, "force_body_n", true)?;
        let tau = vec3(torque_body_nm, "torque_body_nm", true)?;
        let dt = positive("dt_s", dt_s)?;
        self.call("Agent.applied", |a| a.applied(&f, &tau, dt))
    }

    /// The 1-based id.
    #[getter]
    fn id(&self) -> usize {
        self.id
    }

    /// The neighbours' ids, in inbox slot order.
    #[getter]
    fn neighbour_ids(&self) -> Vec<usize> {
        self.neighbour_ids.clone()
    }

    /// The docking port `p_i` (m, target body).
    #[getter]
    fn docking_port_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        array3(py, &self.port_m)
    }

    /// `f_max` per body axis (N): saturate the command's force at it.
    #[getter]
    fn max_force_n(&self) -> f64 {
        self.max_force_n
    }

    /// `τ_max` per body axis (N m): saturate the command's torque at it.
    #[getter]
    fn max_torque_nm(&self) -> f64 {
        self.max_torque_nm
    }

    /// The MPC period `Δt` (s).
    #[getter]
    fn mpc_dt_s(&self) -> f64 {
        self.mpc_dt_s
    }

    /// The control (inner-loop) period (s): call `sense`, `command` and `applied` at it.
    #[getter]
    fn control_dt_s(&self) -> f64 {
        self.control_dt_s
    }

    /// Control ticks per MPC tick: control tick `k` is an MPC tick when `k % substeps == 0`.
    #[getter]
    fn substeps(&self) -> usize {
        self.substeps
    }

    /// The status of the last `sense`.
    #[getter]
    fn nav_status(&self) -> &'static str {
        self.agent().nav_status().as_str()
    }

    /// The current holding radius `r_hold` (m).
    #[getter]
    fn holding_radius_m(&self) -> f64 {
        self.agent().holding_radius_m()
    }

    /// The correction `[Δα, Δβ]` (6,) now held.
    #[getter]
    fn correction<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        array(py, self.agent().correction().as_slice())
    }

    /// Neighbour messages dropped because they held a non-finite number.
    #[getter]
    fn rejected_messages(&self) -> u64 {
        self.agent().rejected_messages()
    }

    /// The own state the controller uses now (a dict of `position_m`, `velocity_mps`,
    /// `attitude`, `angular_velocity_radps`), or `None` while the navigation is lost.
    #[getter]
    fn estimate<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        let Some((own, _)) = self.agent().estimate().copied() else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("position_m", array3(py, &own.position_m))?;
        d.set_item("velocity_mps", array3(py, &own.velocity_mps))?;
        d.set_item("attitude", matrix3(py, &own.attitude)?)?;
        d.set_item(
            "angular_velocity_radps",
            array3(py, &own.angular_velocity_radps),
        )?;
        Ok(Some(d))
    }

    fn __repr__(&self) -> String {
        format!(
            "Agent(id={}, neighbours={:?}, nav={})",
            self.id,
            self.neighbour_ids,
            self.agent().nav_status().as_str()
        )
    }
}
