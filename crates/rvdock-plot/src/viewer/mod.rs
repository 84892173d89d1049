//! `viewer.html`: an interactive 3D replay of a run in one self-contained file.
//!
//! The page opens from `file://` in any current browser with no server and no network. It
//! holds three things, all inline:
//!
//! 1. three.js and its `OrbitControls` (pinned release from the npm registry, bundled into one
//!    classic script: `assets/vendor/three/`, built and checked by
//!    `scripts/vendor-three.sh`, see `assets/vendor/three/README.md`);
//! 2. the viewer's own script and style (`assets/viewer/`);
//! 3. the run as JSON ([`ViewerData`], format [`FORMAT`]), in a
//!    `<script type="application/json">` element.
//!
//! The scene is the target's LVLH frame (x radial, drawn up; y along-track; z orbit normal).
//! The target is a box (the paper gives no dimensions: half extents `r_hold,min / 2`, inside
//! the smallest holding sphere) with its body axes and ports, turning with `R_OT = R_OI R_d`;
//! each servicer is a smaller box with its body axes and its trail, turning with
//! `R_OI R_i`. Keep-out volumes: each servicer's holding sphere `r_hold(t)` around the target,
//! a sphere of radius `r_CAS / 2` around each servicer (two such spheres touch exactly when
//! the pair is at `r_CAS`), the obstacles, and with a `[corridor]` section each port's
//! approach corridor ([`Corridor`]: the cone and the MPC's pyramid, in the target body frame,
//! turning with it; layer `corridors`).
//!
//! The page exposes its state as `window.rvdockViewer` for tests and scripting:
//! `setTime(t_s)`, `time()`, `bodies()` (name, kind, LVLH position and attitude of every body
//! as drawn), `bodyCount()`, `layers()`, `setLayer(name, on)`, `events()`, `panel(id)`,
//! `play()`, `pause()`, `setSpeed(x)`, `ready`, and `data` (the embedded [`ViewerData`]).
//!
//! Size: the samples are decimated to at most [`ViewerOptions::max_body_samples`] (frames ×
//! bodies) so that a long run stays a few megabytes; the paper run is not decimated.
//! Numbers are written with 7 significant digits.

mod build;

use std::path::{Path, PathBuf};

use serde::{Serialize, Serializer};

use crate::page;
use crate::rundir::{RunDirError, RunView};

/// The format name written into the data (`format`); a reader checks it.
pub const FORMAT: &str = "rvdock-viewer/1";

/// Significant digits of the numbers in the embedded JSON.
const DIGITS: usize = 7;

const PAGE: &str = include_str!("../../assets/viewer/viewer.html");
const STYLE: &str = include_str!("../../assets/viewer/viewer.css");
const SCRIPT: &str = include_str!("../../assets/viewer/viewer.js");
const THREE: &str = include_str!("../../assets/vendor/three/three.bundle.min.js");
const THREE_LICENSE: &str = include_str!("../../assets/vendor/three/LICENSE");

/// How to build the data.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewerOptions {
    /// At most this many body samples (frames × (servicers + 1)); every k-th MPC sample is
    /// kept, k the smallest stride that fits, and always the last one.
    pub max_body_samples: usize,
    /// At most this many fault events listed (the rest are counted in
    /// [`ViewerData::events_dropped`]).
    pub max_fault_events: usize,
}

impl Default for ViewerOptions {
    fn default() -> Self {
        Self {
            max_body_samples: 32_000,
            max_fault_events: 500,
        }
    }
}

fn ser_f64s<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(v.iter().map(|x| page::round_sig(*x, DIGITS)))
}

/// A fixed-size array written with [`DIGITS`] significant digits.
struct Rounded<'a>(&'a [f64]);

impl Serialize for Rounded<'_> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        ser_f64s(self.0, s)
    }
}

fn ser_arrays<S: Serializer, const N: usize>(v: &[[f64; N]], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(v.iter().map(|a| Rounded(a)))
}

/// An approach corridor (`docs/design.md`; [`rvdock::control::Corridor`]): a cone fixed in
/// the target body frame, from its apex (behind the port, inside the target) to its mouth,
/// and the inscribed pyramid the MPC constrains the approach with.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Corridor {
    /// Apex `a = p − d_a n̂` (m, target body frame).
    pub apex_m: [f64; 3],
    /// Unit axis `n̂` from the apex into the cone (target body frame).
    pub axis: [f64; 3],
    /// Half-angle `α` (rad), in (0, π/2).
    pub half_angle_rad: f64,
    /// Axial distance from the apex to the corridor's mouth, `d_a + L` (m), > 0.
    pub start_distance_m: f64,
    /// Unit directions of the pyramid's edges from the apex (target body frame; they lie on
    /// the cone); empty: the cone alone is drawn.
    #[serde(serialize_with = "ser_arrays")]
    pub pyramid_edges: Vec<[f64; 3]>,
}

impl Corridor {
    /// The corridor of one port as the controller builds it.
    pub fn of(c: &rvdock::control::Corridor) -> Self {
        let m = c.face_normals.len();
        let v3 = |v: nalgebra::Vector3<f64>| [v.x, v.y, v.z];
        // Edge k is shared by faces k − 1 and k: along the cross product of their normals,
        // oriented into the cone.
        let pyramid_edges = (0..m)
            .map(|k| {
                let e = c.face_normals[(k + m - 1) % m].cross(&c.face_normals[k]);
                let e = e / e.norm().max(f64::MIN_POSITIVE);
                v3(if e.dot(&c.axis) < 0.0 { -e } else { e })
            })
            .collect();
        Self {
            apex_m: v3(c.apex_m),
            axis: v3(c.axis),
            half_angle_rad: c.settings.half_angle_rad,
            start_distance_m: c.settings.apex_offset_m + c.settings.length_m,
            pyramid_edges,
        }
    }
}

/// The target.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TargetTrack {
    /// Half extents of the box drawn for it (m, body frame).
    pub half_extents_m: [f64; 3],
    /// `R_OT`, body → LVLH, per frame, `[w, x, y, z]`.
    #[serde(serialize_with = "ser_arrays")]
    pub attitude_lvlh: Vec<[f64; 4]>,
}

/// One servicer.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ServicerTrack {
    /// 1-based id.
    pub id: usize,
    /// Docking port `p_i` (m, target body frame).
    pub docking_port_m: [f64; 3],
    /// Half extents of the box drawn for it (m, body frame).
    pub half_extents_m: [f64; 3],
    /// Approach corridor, if any.
    pub corridor: Option<Corridor>,
    /// Docked at the end (summary).
    pub docked: bool,
    /// Docking time, the latest of the four convergence times (s), if docked.
    pub t_dock_s: Option<f64>,
    /// `r` (m, LVLH) per frame.
    #[serde(serialize_with = "ser_arrays")]
    pub position_m: Vec<[f64; 3]>,
    /// `R_OI R_i`, body → LVLH, per frame, `[w, x, y, z]`.
    #[serde(serialize_with = "ser_arrays")]
    pub attitude_lvlh: Vec<[f64; 4]>,
    /// `‖ṙ‖` (m/s).
    #[serde(serialize_with = "ser_f64s")]
    pub speed_mps: Vec<f64>,
    /// `‖ω‖` (rad/s).
    #[serde(serialize_with = "ser_f64s")]
    pub angular_rate_radps: Vec<f64>,
    /// `‖f‖`, applied (N).
    #[serde(serialize_with = "ser_f64s")]
    pub force_n: Vec<f64>,
    /// `‖τ‖`, applied (N m).
    #[serde(serialize_with = "ser_f64s")]
    pub torque_nm: Vec<f64>,
    /// `‖r − r_d‖`, distance to its port (m).
    #[serde(serialize_with = "ser_f64s")]
    pub port_distance_m: Vec<f64>,
    /// `r_hold` (m).
    #[serde(serialize_with = "ser_f64s")]
    pub holding_radius_m: Vec<f64>,
    /// MPC outcome per frame, an index into [`ViewerData::labels`].
    pub mpc_status: Vec<u16>,
    /// Navigation status per frame (index into the labels).
    pub nav_status: Vec<u16>,
    /// Fault per frame (index into the labels).
    pub fault: Vec<u16>,
}

/// A keep-out sphere fixed in LVLH.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct ObstacleShape {
    /// Centre (m, LVLH).
    pub center_m: [f64; 3],
    /// Radius (m).
    pub radius_m: f64,
}

/// The keep-out radii of the controller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct KeepOut {
    /// `r_CAS` (m).
    pub servicer_safety_distance_m: f64,
    /// `r_hold,0` (m).
    pub holding_radius_initial_m: f64,
    /// `r_hold,min` (m).
    pub holding_radius_min_m: f64,
}

/// Something to jump to.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ViewerEvent {
    /// When (s).
    pub t_s: f64,
    /// `closest_approach`, `docked` or `fault`.
    pub kind: String,
    /// Short text for the list.
    pub label: String,
    /// The servicers concerned (1-based; empty: all).
    pub servicers: Vec<usize>,
    /// Longer text.
    pub detail: String,
}

/// Everything the page shows (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ViewerData {
    /// [`FORMAT`].
    pub format: String,
    /// Scenario name.
    pub scenario: String,
    /// Truth model.
    pub truth: String,
    /// Every servicer docked.
    pub docked_all: bool,
    /// MPC samples per body in the run.
    pub source_samples: usize,
    /// Every `stride`-th of them is kept.
    pub stride: usize,
    /// Frame times (s).
    #[serde(serialize_with = "ser_f64s")]
    pub t_s: Vec<f64>,
    /// The target.
    pub target: TargetTrack,
    /// The servicers, in id order.
    pub servicers: Vec<ServicerTrack>,
    /// The obstacles.
    pub obstacles: Vec<ObstacleShape>,
    /// Keep-out radii.
    pub keep_out: KeepOut,
    /// The strings the status arrays index.
    pub labels: Vec<String>,
    /// Events, in time order.
    pub events: Vec<ViewerEvent>,
    /// Fault events not listed.
    pub events_dropped: u64,
}

/// Why the viewer could not be made.
#[derive(Debug, thiserror::Error)]
pub enum ViewerError {
    /// The run could not be read.
    #[error(transparent)]
    Run(#[from] RunDirError),
    /// The data are inconsistent (a field named, with the reason).
    #[error("viewer data, {field}: {reason}")]
    Invalid {
        /// The field, e.g. `servicers[1].position_m`.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// The page could not be written.
    #[error(transparent)]
    Write(#[from] page::PageWriteError),
}

impl ViewerData {
    /// The data of a run in memory.
    pub fn from_run(
        sc: &rvdock::scenario::Scenario,
        run: &rvdock::sim::RunResult,
        opts: &ViewerOptions,
    ) -> Result<Self, ViewerError> {
        Self::from_view(&RunView::from_run(sc, run)?, opts)
    }

    /// The data of a finished run directory (see [`crate::rundir::read_run_dir`]).
    pub fn from_dir(dir: &Path, opts: &ViewerOptions) -> Result<Self, ViewerError> {
        Self::from_view(&crate::rundir::read_run_dir(dir)?, opts)
    }

    /// The data of a run as read.
    pub fn from_view(run: &RunView, opts: &ViewerOptions) -> Result<Self, ViewerError> {
        let d = build::build(run, opts)?;
        d.validate()?;
        Ok(d)
    }

    /// Check that every array has one entry per frame, the numbers that must be finite are,
    /// and the label indices exist.
    pub fn validate(&self) -> Result<(), ViewerError> {
        let bad = |field: String, reason: String| Err(ViewerError::Invalid { field, reason });
        let n = self.t_s.len();
        if n == 0 {
            return bad("t_s".into(), "no frames".into());
        }
        if let Some(k) = crate::rundir::first_not_increasing(&self.t_s) {
            return bad(format!("t_s[{k}]"), "times must increase".into());
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !finite(&self.target.half_extents_m)
            || self.target.half_extents_m.iter().any(|h| *h <= 0.0)
        {
            return bad(
                "target.half_extents_m".into(),
                "must be finite and > 0".into(),
            );
        }
        if self.target.attitude_lvlh.len() != n {
            return bad(
                "target.attitude_lvlh".into(),
                format!("{} entries for {n} frames", self.target.attitude_lvlh.len()),
            );
        }
        for (i, s) in self.servicers.iter().enumerate() {
            let f = |name: &str| format!("servicers[{i}].{name}");
            let lens = [
                ("position_m", s.position_m.len()),
                ("attitude_lvlh", s.attitude_lvlh.len()),
                ("speed_mps", s.speed_mps.len()),
                ("angular_rate_radps", s.angular_rate_radps.len()),
                ("force_n", s.force_n.len()),
                ("torque_nm", s.torque_nm.len()),
                ("port_distance_m", s.port_distance_m.len()),
                ("holding_radius_m", s.holding_radius_m.len()),
                ("mpc_status", s.mpc_status.len()),
                ("nav_status", s.nav_status.len()),
                ("fault", s.fault.len()),
            ];
            for (name, len) in lens {
                if len != n {
                    return bad(f(name), format!("{len} entries for {n} frames"));
                }
            }
            for (name, v) in [
                ("mpc_status", &s.mpc_status),
                ("nav_status", &s.nav_status),
                ("fault", &s.fault),
            ] {
                if let Some(k) = v.iter().position(|&l| l as usize >= self.labels.len()) {
                    return bad(
                        format!("{}[{k}]", f(name)),
                        format!("label {} of {}", v[k], self.labels.len()),
                    );
                }
            }
            if !finite(&s.docking_port_m) {
                return bad(f("docking_port_m"), "must be finite".into());
            }
            if !finite(&s.half_extents_m) || s.half_extents_m.iter().any(|h| *h <= 0.0) {
                return bad(f("half_extents_m"), "must be finite and > 0".into());
            }
            if let Some(c) = &s.corridor {
                let norm = c.axis.iter().map(|a| a * a).sum::<f64>().sqrt();
                if !finite(&c.apex_m) || !finite(&c.axis) || (norm - 1.0).abs() > 1e-6 {
                    return bad(
                        f("corridor"),
                        "apex_m must be finite and axis a unit vector".into(),
                    );
                }
                if !(c.half_angle_rad > 0.0 && c.half_angle_rad < std::f64::consts::FRAC_PI_2) {
                    return bad(
                        f("corridor.half_angle_rad"),
                        format!("{} is not in (0, π/2)", c.half_angle_rad),
                    );
                }
                if let Some(k) = c.pyramid_edges.iter().position(|e| {
                    let n = e.iter().map(|a| a * a).sum::<f64>().sqrt();
                    !finite(e) || (n - 1.0).abs() > 1e-6
                }) {
                    return bad(
                        format!("{}[{k}]", f("corridor.pyramid_edges")),
                        "must be a unit vector".into(),
                    );
                }
                if !(c.start_distance_m > 0.0 && c.start_distance_m.is_finite()) {
                    return bad(
                        f("corridor.start_distance_m"),
                        format!("{} is not a finite distance > 0", c.start_distance_m),
                    );
                }
            }
        }
        for (o, ob) in self.obstacles.iter().enumerate() {
            if !(finite(&ob.center_m) && ob.radius_m > 0.0 && ob.radius_m.is_finite()) {
                return bad(
                    format!("obstacles[{o}]"),
                    "centre must be finite, radius finite and > 0".into(),
                );
            }
        }
        Ok(())
    }

    /// The data as the JSON the page embeds.
    pub fn to_json(&self) -> Result<String, ViewerError> {
        serde_json::to_string(self).map_err(|e| ViewerError::Invalid {
            field: "(whole)".into(),
            reason: e.to_string(),
        })
    }
}

/// The whole `viewer.html` page for `data`.
pub fn viewer_html(data: &ViewerData) -> Result<String, ViewerError> {
    with_pieces(data, |pieces| Ok(pieces.concat()))
}

/// `emit` of the pieces that make `viewer.html` for `data`, in order: the template's text
/// between its placeholders, and what each placeholder stands for (the vendored scripts as
/// they are when they need no escape, so that the page is never copied whole).
fn with_pieces<T>(
    data: &ViewerData,
    emit: impl FnOnce(&[&str]) -> Result<T, ViewerError>,
) -> Result<T, ViewerError> {
    data.validate()?;
    let json = data.to_json()?;
    let json = page::json_in_script(&json);
    let title = page::escape(&format!("rvdock viewer: {}", data.scenario));
    // Inside a JavaScript comment: the licence text must not close it.
    let license = THREE_LICENSE.trim().replace("*/", "* /");
    let license = page::js_in_script(&license);
    let (three, script) = (page::js_in_script(THREE), page::js_in_script(SCRIPT));
    // Placeholders are replaced in one pass, in order, so that no inserted text is scanned
    // for a later placeholder.
    let parts: [(&str, &str); 6] = [
        ("{{TITLE}}", &title),
        ("/*{{STYLE}}*/", STYLE),
        ("{{THREE_LICENSE}}", &license),
        ("/*{{THREE}}*/", &three),
        ("{{DATA}}", &json),
        ("/*{{SCRIPT}}*/", &script),
    ];
    let pieces = fill(PAGE, &parts).map_err(|reason| ViewerError::Invalid {
        field: "assets/viewer/viewer.html".into(),
        reason,
    })?;
    emit(&pieces)
}

/// `template` with each placeholder replaced once, in the given order, as its pieces.
pub(crate) fn fill<'a>(
    template: &'a str,
    parts: &[(&str, &'a str)],
) -> Result<Vec<&'a str>, String> {
    let mut out = Vec::with_capacity(2 * parts.len() + 1);
    let mut rest = template;
    for &(key, value) in parts {
        let k = rest.find(key).ok_or_else(|| {
            format!("the template lacks the placeholder {key} (or has it out of order)")
        })?;
        out.push(&rest[..k]);
        out.push(value);
        rest = &rest[k + key.len()..];
    }
    out.push(rest);
    Ok(out)
}

/// Write `dir/viewer.html` for `data`; returns its path.
pub fn write_viewer(dir: &Path, data: &ViewerData) -> Result<PathBuf, ViewerError> {
    let path = dir.join("viewer.html");
    with_pieces(data, |pieces| Ok(page::write_page_pieces(&path, pieces)?))?;
    Ok(path)
}

#[cfg(test)]
pub(crate) mod tests;
