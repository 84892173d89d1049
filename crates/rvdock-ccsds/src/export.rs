//! A run as CCSDS messages: what is written, from which typed inputs, and how.
//!
//! Inputs ([`RunEphemeris`]): the scenario epoch `t₀` (UTC), whether the truth has J2, and at
//! each sample time `t` (SI seconds from `t₀`) the target's ECI state `(r_T, v_T)`, its
//! attitude `q_IB` (body → ECI) and `R_OI` (ECI → LVLH); and for each servicer, its LVLH
//! position `r`, rotating-frame velocity `ṙ` and attitude `q_IB`.
//!
//! A servicer's ECI state follows from the target's orbit (paper frame `O`: x radial, y
//! along-track, z orbit normal):
//!
//! ```text
//! r_I = r_T + R_IO r,        v_I = v_T + R_IO (ṙ + ω_O × r),
//! ω_O = [ |r_T| (a_T·ẑ)/|h|, 0, |h|/|r_T|² ]  (LVLH coordinates),  h = r_T × v_T,
//! ```
//!
//! with `a_T` the target's gravity acceleration (point mass, plus J2 when the truth has it:
//! then `ω_x ≠ 0`). The frame, its rate and the transformation are the core library's
//! ([`LvlhFrame::from_eci`], [`LvlhFrame::relative_from_lvlh`], [`gravity_mps2`]), the ones
//! the simulator uses to produce `r`, `ṙ`. The `R_OI` given is checked against the frame of
//! `(r_T, v_T)` to [`FRAME_TOLERANCE_RAD`], which catches a target state that does not belong
//! to the sample.
//!
//! Messages ([`export`]):
//!
//! | file | message | frame | content |
//! |---|---|---|---|
//! | `target.oem` | OEM 3.0 | `EME2000`, centre `EARTH` | `r_T`, `v_T` |
//! | `target.aem` | AEM 2.0 | `EME2000` → `SC_BODY_1` | target `q_IB` |
//! | `servicer_<i>.oem` | OEM 3.0 | `EME2000`, centre `EARTH` | `r_I`, `v_I` |
//! | `servicer_<i>.aem` | AEM 2.0 | `EME2000` → `SC_BODY_1` | servicer `q_IB` |
//! | `servicer_<i>_lvlh.oem` | OEM 3.0 (optional) | `RSW_ROTATING`, centre: the target's `OBJECT_ID` | `r`, `ṙ` |
//!
//! With the CW truth model the target's state is the model's circular reference orbit
//! (`TargetOrbit::eci_state`), whose LVLH frame is the CW frame (`ω_O = [0, 0, n]`).
//!
//! The simulator's inertial frame is written as `EME2000` (the scenario's elements are taken
//! as EME2000 elements; the truth model has no precession or nutation to distinguish them).
//! `RSW_ROTATING` (SANA orbit-relative frames; RSW = RTN of ODM annex C8) is the target's LVLH
//! frame with velocities differentiated in the rotating frame. Names: `TARGET` /
//! `RVDOCK-TARGET`, `SERVICER <i>` / `RVDOCK-SERVICER-<i>` (`OBJECT_NAME` / `OBJECT_ID`,
//! `i` 1-based). Recommended interpolation: OEM `HERMITE` degree 3 (positions with
//! velocities), AEM `LINEAR` degree 1.

use std::path::{Path, PathBuf};

use nalgebra::{UnitQuaternion, Vector3};
use rvdock::dynamics::gravity_mps2;
use rvdock::math::LvlhFrame;
use rvdock::time::{EpochError, UtcEpoch};

use crate::aem::{Aem, AemMetadata, AemSegment, AttitudeState};
use crate::kvn::Header;
use crate::oem::{Interpolation, Oem, OemMetadata, OemSegment, StateVector, WriteError};

/// Largest angle (rad) between the `R_OI` given with a sample and the LVLH frame of the
/// target's ECI state.
pub const FRAME_TOLERANCE_RAD: f64 = 1e-8;

/// The target at one sample time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TargetSample {
    /// Time from the scenario epoch (s).
    pub t_s: f64,
    /// `r_T`, ECI (m).
    pub position_eci_m: Vector3<f64>,
    /// `v_T`, ECI (m/s).
    pub velocity_eci_mps: Vector3<f64>,
    /// Attitude, body → ECI (`v_I = q v_B q*`).
    pub q_body_to_eci: UnitQuaternion<f64>,
    /// `R_OI`, ECI → LVLH.
    pub q_eci_to_lvlh: UnitQuaternion<f64>,
}

/// One servicer at one sample time (the time is the target sample's with the same index).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ServicerSample {
    /// `r`, target LVLH (m).
    pub position_lvlh_m: Vector3<f64>,
    /// `ṙ`, the derivative in the rotating LVLH frame, LVLH coordinates (m/s).
    pub velocity_lvlh_mps: Vector3<f64>,
    /// Attitude, body → ECI.
    pub q_body_to_eci: UnitQuaternion<f64>,
}

/// A run's states, sample by sample.
#[derive(Debug, Clone, PartialEq)]
pub struct RunEphemeris {
    /// `t = 0` (the scenario epoch).
    pub epoch: UtcEpoch,
    /// The truth includes J2 (only the nonlinear model can): the LVLH frame's `ω_x`.
    pub j2: bool,
    /// The target, at strictly increasing times.
    pub target: Vec<TargetSample>,
    /// `servicers[i][k]`: servicer `i + 1` at the time of `target[k]`.
    pub servicers: Vec<Vec<ServicerSample>>,
}

/// What goes into the headers, and which messages.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportOptions {
    /// `CREATION_DATE` (the caller's clock; fixed for reproducible files).
    pub creation_date: UtcEpoch,
    /// `ORIGINATOR`. Default `RVDOCK`.
    pub originator: String,
    /// One header `COMMENT` line naming the run (e.g. the scenario name), if any.
    pub run_comment: Option<String>,
    /// Also write each servicer's relative OEM in the target's LVLH frame. Default true.
    pub relative: bool,
}

impl ExportOptions {
    /// Defaults with this creation date.
    pub fn new(creation_date: UtcEpoch) -> Self {
        Self {
            creation_date,
            originator: "RVDOCK".into(),
            run_comment: None,
            relative: true,
        }
    }
}

/// A message and the file name it is written under.
#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    /// File name (`target.oem`, …).
    pub file_name: String,
    /// KVN text.
    pub kvn: String,
}

/// Why a run could not be exported.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// No target samples.
    #[error("the run has no samples")]
    NoSamples,
    /// A servicer with a different number of samples than the target.
    #[error("servicer {id} has {got} samples, the target {expected}")]
    Samples {
        /// 1-based servicer.
        id: usize,
        /// Its samples.
        got: usize,
        /// The target's.
        expected: usize,
    },
    /// A NaN or infinite input.
    #[error("{body}, sample {sample} (t = {t_s} s): {field} is not finite")]
    NonFinite {
        /// `target` or `servicer <i>`.
        body: String,
        /// 0-based sample.
        sample: usize,
        /// Its time (s).
        t_s: f64,
        /// Which input.
        field: &'static str,
    },
    /// A time that cannot be labelled, or that does not increase.
    #[error("sample {sample} (t = {t_s} s): {reason}")]
    Time {
        /// 0-based sample.
        sample: usize,
        /// Its time (s).
        t_s: f64,
        /// Why.
        reason: String,
    },
    /// The target's ECI state has no LVLH frame (`r = 0` or `r ∥ v`).
    #[error("sample {sample} (t = {t_s} s): the target's r and v do not define an LVLH frame")]
    Degenerate {
        /// 0-based sample.
        sample: usize,
        /// Its time (s).
        t_s: f64,
    },
    /// `R_OI` does not match the frame of the target's state.
    #[error("sample {sample} (t = {t_s} s): R_OI is {angle_rad:e} rad from the LVLH frame of the target's ECI state (tolerance {FRAME_TOLERANCE_RAD:e})")]
    FrameMismatch {
        /// 0-based sample.
        sample: usize,
        /// Its time (s).
        t_s: f64,
        /// The angle between them (rad).
        angle_rad: f64,
    },
    /// A message broke a rule of the standard.
    #[error("{file}: {source}")]
    Message {
        /// The file.
        file: String,
        /// The rule.
        source: WriteError,
    },
    /// A file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
}

const TARGET_NAME: &str = "TARGET";
const TARGET_ID: &str = "RVDOCK-TARGET";

fn servicer_name(i: usize) -> String {
    format!("SERVICER {}", i + 1)
}

fn servicer_id(i: usize) -> String {
    format!("RVDOCK-SERVICER-{}", i + 1)
}

/// The run checked, with each sample's epoch and LVLH frame.
struct Checked<'a> {
    run: &'a RunEphemeris,
    epochs: Vec<UtcEpoch>,
    frames: Vec<LvlhFrame>,
}

fn finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

fn check(run: &RunEphemeris) -> Result<Checked<'_>, ExportError> {
    if run.target.is_empty() {
        return Err(ExportError::NoSamples);
    }
    for (i, s) in run.servicers.iter().enumerate() {
        if s.len() != run.target.len() {
            return Err(ExportError::Samples {
                id: i + 1,
                got: s.len(),
                expected: run.target.len(),
            });
        }
    }
    let mut epochs: Vec<UtcEpoch> = Vec::with_capacity(run.target.len());
    let mut frames = Vec::with_capacity(run.target.len());
    for (k, t) in run.target.iter().enumerate() {
        let nonfinite = |body: String, field| ExportError::NonFinite {
            body,
            sample: k,
            t_s: t.t_s,
            field,
        };
        let time = |reason: String| ExportError::Time {
            sample: k,
            t_s: t.t_s,
            reason,
        };
        for (field, ok) in [
            ("t_s", t.t_s.is_finite()),
            ("position_eci_m", finite(t.position_eci_m.as_slice())),
            ("velocity_eci_mps", finite(t.velocity_eci_mps.as_slice())),
            ("q_body_to_eci", finite(t.q_body_to_eci.coords.as_slice())),
            ("q_eci_to_lvlh", finite(t.q_eci_to_lvlh.coords.as_slice())),
        ] {
            if !ok {
                return Err(nonfinite("target".into(), field));
            }
        }
        for (i, s) in run.servicers.iter().enumerate() {
            let s = &s[k];
            for (field, ok) in [
                ("position_lvlh_m", finite(s.position_lvlh_m.as_slice())),
                ("velocity_lvlh_mps", finite(s.velocity_lvlh_mps.as_slice())),
                ("q_body_to_eci", finite(s.q_body_to_eci.coords.as_slice())),
            ] {
                if !ok {
                    return Err(nonfinite(format!("servicer {}", i + 1), field));
                }
            }
        }
        let e = run
            .epoch
            .plus_seconds(t.t_s)
            .map_err(|e: EpochError| time(e.to_string()))?;
        if let Some(prev) = epochs.last() {
            if e <= *prev {
                return Err(time(
                    "the time does not increase (to the nanosecond) from the sample before".into(),
                ));
            }
        }
        epochs.push(e);
        let (r, v) = (t.position_eci_m, t.velocity_eci_mps);
        if r.norm() == 0.0 || r.cross(&v).norm() <= 1e-12 * r.norm() * v.norm() {
            return Err(ExportError::Degenerate {
                sample: k,
                t_s: t.t_s,
            });
        }
        let frame = LvlhFrame::from_eci(&r, &v, &gravity_mps2(&r, run.j2), &Vector3::zeros());
        let angle_rad =
            (t.q_eci_to_lvlh.inverse() * UnitQuaternion::from_rotation_matrix(&frame.r_oi)).angle();
        if angle_rad > FRAME_TOLERANCE_RAD {
            return Err(ExportError::FrameMismatch {
                sample: k,
                t_s: t.t_s,
                angle_rad,
            });
        }
        frames.push(frame);
    }
    Ok(Checked {
        run,
        epochs,
        frames,
    })
}

/// An ECI position (m) and velocity (m/s).
pub type EciState = (Vector3<f64>, Vector3<f64>);

/// Servicer `servicer` (0-based)'s ECI states `(r_I, v_I)`, sample by sample (see the
/// [module docs](self)).
pub fn servicer_eci_states(
    run: &RunEphemeris,
    servicer: usize,
) -> Result<Vec<EciState>, ExportError> {
    let c = check(run)?;
    Ok(eci_states(&c, servicer))
}

fn eci_states(c: &Checked<'_>, i: usize) -> Vec<EciState> {
    c.run.servicers[i]
        .iter()
        .zip(&c.run.target)
        .zip(&c.frames)
        .map(|((s, t), f)| {
            let (dr, dv) = f.relative_from_lvlh(&s.position_lvlh_m, &s.velocity_lvlh_mps);
            (t.position_eci_m + dr, t.velocity_eci_mps + dv)
        })
        .collect()
}

/// Quaternions with consecutive dot products ≥ 0 (the same rotations).
fn continuous(qs: impl Iterator<Item = UnitQuaternion<f64>>) -> Vec<UnitQuaternion<f64>> {
    let mut out: Vec<UnitQuaternion<f64>> = Vec::new();
    for q in qs {
        let q = match out.last() {
            Some(p) if p.coords.dot(&q.coords) < 0.0 => {
                UnitQuaternion::new_unchecked(-q.into_inner())
            }
            _ => q,
        };
        out.push(q);
    }
    out
}

fn header(c: &Checked<'_>, opts: &ExportOptions) -> Header {
    let mut comments = vec![
        "Simulated by rvdock (decentralized multi-servicer rendezvous and docking)".to_string(),
        format!(
            "t = 0 s of the run is {} UTC (scenario epoch)",
            crate::kvn::epoch(&c.run.epoch)
        ),
    ];
    if let Some(rc) = &opts.run_comment {
        comments.push(rc.clone());
    }
    Header {
        comments,
        creation_date: opts.creation_date,
        originator: opts.originator.clone(),
        message_id: None,
    }
}

/// What tells one OEM from another.
struct OemNames {
    object_name: String,
    object_id: String,
    center_name: String,
    ref_frame: String,
    comments: Vec<String>,
}

fn oem_message(
    c: &Checked<'_>,
    opts: &ExportOptions,
    names: OemNames,
    states: Vec<EciState>,
) -> Oem {
    let OemNames {
        object_name,
        object_id,
        center_name,
        ref_frame,
        comments,
    } = names;
    Oem {
        header: header(c, opts),
        segments: vec![OemSegment {
            metadata: OemMetadata {
                comments,
                object_name,
                object_id,
                center_name,
                ref_frame,
                start_time: c.epochs[0],
                stop_time: *c.epochs.last().expect("checked non-empty"),
                interpolation: Some(Interpolation {
                    method: "HERMITE".into(),
                    degree: 3,
                }),
            },
            states: c
                .epochs
                .iter()
                .zip(states)
                .map(|(e, (p, v))| StateVector {
                    epoch: *e,
                    position_m: p,
                    velocity_mps: v,
                })
                .collect(),
        }],
    }
}

fn aem_message(
    c: &Checked<'_>,
    opts: &ExportOptions,
    object_name: String,
    object_id: String,
    q_body_to_eci: impl Iterator<Item = UnitQuaternion<f64>>,
) -> Aem {
    Aem {
        header: header(c, opts),
        segments: vec![AemSegment {
            metadata: AemMetadata {
                comments: vec![
                    "Quaternion from EME2000 to SC_BODY_1 (ADM 2.0 annex F): it carries the".into(),
                    "EME2000 axes onto the body axes, i.e. it is the body-to-ECI quaternion".into(),
                    "q_IB (v_ECI = q v_body q*); data lines EPOCH Q1 Q2 Q3 QC, scalar last.".into(),
                ],
                object_name,
                object_id,
                center_name: Some("EARTH".into()),
                ref_frame_a: "EME2000".into(),
                ref_frame_b: "SC_BODY_1".into(),
                start_time: c.epochs[0],
                stop_time: *c.epochs.last().expect("checked non-empty"),
                interpolation: Some(Interpolation {
                    method: "LINEAR".into(),
                    degree: 1,
                }),
            },
            states: c
                .epochs
                .iter()
                .zip(continuous(q_body_to_eci))
                .map(|(e, q)| AttitudeState {
                    epoch: *e,
                    quaternion: q,
                })
                .collect(),
        }],
    }
}

const ECI_COMMENT: &str = "Centre of mass in EME2000 (the simulator's inertial frame)";

/// The target's OEM (EME2000).
pub fn target_oem(run: &RunEphemeris, opts: &ExportOptions) -> Result<Oem, ExportError> {
    let c = check(run)?;
    Ok(target_oem_of(&c, opts))
}

fn target_oem_of(c: &Checked<'_>, opts: &ExportOptions) -> Oem {
    let states = c
        .run
        .target
        .iter()
        .map(|t| (t.position_eci_m, t.velocity_eci_mps))
        .collect();
    oem_message(
        c,
        opts,
        OemNames {
            object_name: TARGET_NAME.into(),
            object_id: TARGET_ID.into(),
            center_name: "EARTH".into(),
            ref_frame: "EME2000".into(),
            comments: vec![ECI_COMMENT.into()],
        },
        states,
    )
}

/// The target's AEM (EME2000 → SC_BODY_1).
pub fn target_aem(run: &RunEphemeris, opts: &ExportOptions) -> Result<Aem, ExportError> {
    let c = check(run)?;
    Ok(target_aem_of(&c, opts))
}

fn target_aem_of(c: &Checked<'_>, opts: &ExportOptions) -> Aem {
    aem_message(
        c,
        opts,
        TARGET_NAME.into(),
        TARGET_ID.into(),
        c.run.target.iter().map(|t| t.q_body_to_eci),
    )
}

/// Servicer `servicer` (0-based)'s OEM in EME2000.
pub fn servicer_oem(
    run: &RunEphemeris,
    servicer: usize,
    opts: &ExportOptions,
) -> Result<Oem, ExportError> {
    let c = check(run)?;
    Ok(servicer_oem_of(&c, servicer, opts))
}

fn servicer_oem_of(c: &Checked<'_>, i: usize, opts: &ExportOptions) -> Oem {
    oem_message(
        c,
        opts,
        OemNames {
            object_name: servicer_name(i),
            object_id: servicer_id(i),
            center_name: "EARTH".into(),
            ref_frame: "EME2000".into(),
            comments: vec![
                ECI_COMMENT.into(),
                "from the target's orbit and the relative LVLH state (r, r'):".into(),
                "r_I = r_T + R_IO r, v_I = v_T + R_IO (r' + w_O x r)".into(),
            ],
        },
        eci_states(c, i),
    )
}

/// Servicer `servicer` (0-based)'s AEM.
pub fn servicer_aem(
    run: &RunEphemeris,
    servicer: usize,
    opts: &ExportOptions,
) -> Result<Aem, ExportError> {
    let c = check(run)?;
    Ok(servicer_aem_of(&c, servicer, opts))
}

fn servicer_aem_of(c: &Checked<'_>, i: usize, opts: &ExportOptions) -> Aem {
    aem_message(
        c,
        opts,
        servicer_name(i),
        servicer_id(i),
        c.run.servicers[i].iter().map(|s| s.q_body_to_eci),
    )
}

/// Servicer `servicer` (0-based)'s OEM relative to the target, in its LVLH frame
/// (`RSW_ROTATING`, centre `RVDOCK-TARGET`).
pub fn relative_oem(
    run: &RunEphemeris,
    servicer: usize,
    opts: &ExportOptions,
) -> Result<Oem, ExportError> {
    let c = check(run)?;
    Ok(relative_oem_of(&c, servicer, opts))
}

fn relative_oem_of(c: &Checked<'_>, i: usize, opts: &ExportOptions) -> Oem {
    let states = c.run.servicers[i]
        .iter()
        .map(|s| (s.position_lvlh_m, s.velocity_lvlh_mps))
        .collect();
    oem_message(
        c,
        opts,
        OemNames {
            object_name: servicer_name(i),
            object_id: servicer_id(i),
            center_name: TARGET_ID.into(),
            ref_frame: "RSW_ROTATING".into(),
            comments: vec![
                "Relative to the target's centre of mass, in its LVLH frame: R radial,".into(),
                "W along the orbital angular momentum, S = W x R (along-track).".into(),
                "Velocities are time derivatives in the rotating frame.".into(),
            ],
        },
        states,
    )
}

/// Every message of the run: `target.oem`, `target.aem`, and per servicer `servicer_<i>.oem`,
/// `servicer_<i>.aem` and (if [`ExportOptions::relative`]) `servicer_<i>_lvlh.oem`.
pub fn export(run: &RunEphemeris, opts: &ExportOptions) -> Result<Vec<Message>, ExportError> {
    let c = check(run)?;
    let mut out = Vec::new();
    push(&mut out, "target.oem", target_oem_of(&c, opts).to_kvn())?;
    push(&mut out, "target.aem", target_aem_of(&c, opts).to_kvn())?;
    for i in 0..run.servicers.len() {
        let n = i + 1;
        push(
            &mut out,
            &format!("servicer_{n}.oem"),
            servicer_oem_of(&c, i, opts).to_kvn(),
        )?;
        push(
            &mut out,
            &format!("servicer_{n}.aem"),
            servicer_aem_of(&c, i, opts).to_kvn(),
        )?;
        if opts.relative {
            push(
                &mut out,
                &format!("servicer_{n}_lvlh.oem"),
                relative_oem_of(&c, i, opts).to_kvn(),
            )?;
        }
    }
    Ok(out)
}

fn push(
    out: &mut Vec<Message>,
    file_name: &str,
    kvn: Result<String, WriteError>,
) -> Result<(), ExportError> {
    let kvn = kvn.map_err(|source| ExportError::Message {
        file: file_name.to_string(),
        source,
    })?;
    out.push(Message {
        file_name: file_name.to_string(),
        kvn,
    });
    Ok(())
}

/// [`export`] into `dir` (created if needed), each file written to a temporary name and
/// renamed into place. Returns the paths written.
pub fn write_dir(
    dir: &Path,
    run: &RunEphemeris,
    opts: &ExportOptions,
) -> Result<Vec<PathBuf>, ExportError> {
    let messages = export(run, opts)?;
    std::fs::create_dir_all(dir).map_err(|source| ExportError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut paths = Vec::with_capacity(messages.len());
    for m in messages {
        let path = dir.join(&m.file_name);
        let tmp = dir.join(format!(".{}.tmp-{}", m.file_name, std::process::id()));
        let io = |source| ExportError::Io {
            path: path.clone(),
            source,
        };
        std::fs::write(&tmp, m.kvn.as_bytes()).map_err(io)?;
        if let Err(e) = std::fs::rename(&tmp, &path) {
            let _ = std::fs::remove_file(&tmp);
            return Err(io(e));
        }
        paths.push(path);
    }
    Ok(paths)
}
