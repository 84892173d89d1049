//! The Attitude Ephemeris Message, CCSDS 504.0-B-2 (ADM version 2.0) §4, in KVN, with
//! `ATTITUDE_TYPE = QUATERNION`.
//!
//! # The quaternion convention
//!
//! ADM 2.0 fixes both what was free in 1.0 (`ATTITUDE_DIR`, `QUATERNION_TYPE`, removed,
//! annex J items 4, 5, 7):
//!
//! * **Direction**: the quaternion "from `REF_FRAME_A` to `REF_FRAME_B`" is the rotation that
//!   carries the basis vectors of A onto those of B (annex F2.1). Its frame-transformation
//!   matrix is `X_B = M_BA X_A` with `M_BA = R(q)ᵀ`, `R(q)` the usual (active) rotation matrix
//!   of `q`.
//! * **Order**: data lines are `EPOCH Q1 Q2 Q3 QC`, the scalar `QC = cos(φ/2)` last
//!   (table 4-4), `(Q1, Q2, Q3) = e sin(φ/2)`.
//!
//! rvdock writes `REF_FRAME_A = EME2000`, `REF_FRAME_B = SC_BODY_1`. The body axes are the
//! images of the EME2000 axes under `q`, so `R(q)` has the body axes (in EME2000) as its
//! columns: `R(q) = R_IB`, the body → ECI rotation (`v_I = R_IB v_B`). The AEM quaternion is
//! therefore exactly the body → ECI quaternion of the simulator (nalgebra
//! `UnitQuaternion`, `q v_B q* = v_I`), written `(i, j, k, w)`:
//!
//! ```text
//! Q1 Q2 Q3 QC = q_IB.i  q_IB.j  q_IB.k  q_IB.w,      M_BA = R_IBᵀ = R_BI (ECI → body)
//! ```
//!
//! [`AttitudeState::quaternion`] holds this `q` (A → B in the standard's sense). Its sign is
//! free (`q` and `−q` are one rotation); the exporter keeps consecutive samples on the same
//! hemisphere (`q_k · q_{k−1} ≥ 0`) so that interpolating the components is meaningful.
//!
//! The reader ([`Aem::from_kvn`]) reads version 2.0 only (1.0's direction and component order
//! are per-file keywords with other meanings), `TIME_SYSTEM = UTC`, and quaternion data lines
//! whose norm is 1 within 1e-6 (then normalised).

use nalgebra::{Quaternion, UnitQuaternion};
use rvdock::time::UtcEpoch;

use crate::kvn::{
    self, check_comment, check_text, epoch, expect_marker, fixed, read_fields, Header, Line,
    ReadError, Writer,
};
use crate::oem::{check_timeline, WriteError};

/// `CCSDS_AEM_VERS` written.
pub const AEM_VERSION: &str = "2.0";

/// AEM metadata (table 4-3); `TIME_SYSTEM = UTC`, `ATTITUDE_TYPE = QUATERNION`.
#[derive(Debug, Clone, PartialEq)]
pub struct AemMetadata {
    /// `COMMENT` lines after `META_START`.
    pub comments: Vec<String>,
    /// `OBJECT_NAME`.
    pub object_name: String,
    /// `OBJECT_ID`.
    pub object_id: String,
    /// `CENTER_NAME`, optional.
    pub center_name: Option<String>,
    /// `REF_FRAME_A`: the start of the rotation (e.g. `EME2000`).
    pub ref_frame_a: String,
    /// `REF_FRAME_B`: its end (e.g. `SC_BODY_1`).
    pub ref_frame_b: String,
    /// `START_TIME`.
    pub start_time: UtcEpoch,
    /// `STOP_TIME`.
    pub stop_time: UtcEpoch,
    /// `INTERPOLATION_METHOD` and `INTERPOLATION_DEGREE`.
    pub interpolation: Option<crate::oem::Interpolation>,
}

/// One attitude data line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeState {
    /// Epoch.
    pub epoch: UtcEpoch,
    /// The quaternion from `REF_FRAME_A` to `REF_FRAME_B` (see the [module docs](self)); for
    /// A = EME2000, B = SC_BODY_1 it is the body → ECI quaternion `q_IB`.
    pub quaternion: UnitQuaternion<f64>,
}

/// Metadata and its data lines.
#[derive(Debug, Clone, PartialEq)]
pub struct AemSegment {
    /// Metadata.
    pub metadata: AemMetadata,
    /// Data lines, strictly increasing in time.
    pub states: Vec<AttitudeState>,
}

/// An Attitude Ephemeris Message.
#[derive(Debug, Clone, PartialEq)]
pub struct Aem {
    /// Header.
    pub header: Header,
    /// Segments.
    pub segments: Vec<AemSegment>,
}

const META_ORDER: [&str; 15] = [
    "OBJECT_NAME",
    "OBJECT_ID",
    "CENTER_NAME",
    "REF_FRAME_A",
    "REF_FRAME_B",
    "TIME_SYSTEM",
    "START_TIME",
    "USEABLE_START_TIME",
    "USEABLE_STOP_TIME",
    "STOP_TIME",
    "ATTITUDE_TYPE",
    "EULER_ROT_SEQ",
    "ANGVEL_FRAME",
    "INTERPOLATION_METHOD",
    "INTERPOLATION_DEGREE",
];

impl Aem {
    /// The message as KVN text, after checking it against the standard's rules.
    pub fn to_kvn(&self) -> Result<String, WriteError> {
        self.header.check().map_err(WriteError::Field)?;
        let mut w = Writer::default();
        self.header.write(&mut w, "CCSDS_AEM_VERS", AEM_VERSION);
        for (si, seg) in self.segments.iter().enumerate() {
            let m = &seg.metadata;
            let field = |key: &str, v: &str| {
                check_text(v).map_err(|e| WriteError::Field(format!("segment {si}: {key} {e}")))
            };
            field("OBJECT_NAME", &m.object_name)?;
            field("OBJECT_ID", &m.object_id)?;
            if let Some(c) = &m.center_name {
                field("CENTER_NAME", c)?;
            }
            field("REF_FRAME_A", &m.ref_frame_a)?;
            field("REF_FRAME_B", &m.ref_frame_b)?;
            for c in &m.comments {
                check_comment(c).map_err(WriteError::Field)?;
            }
            if seg.states.is_empty() {
                return Err(WriteError::Empty { segment: si });
            }
            check_timeline(
                si,
                &m.start_time,
                &m.stop_time,
                seg.states.iter().map(|s| s.epoch),
            )?;
            w.line("");
            w.line("META_START");
            for c in &m.comments {
                w.comment(c);
            }
            w.pair("OBJECT_NAME", &m.object_name);
            w.pair("OBJECT_ID", &m.object_id);
            if let Some(c) = &m.center_name {
                w.pair("CENTER_NAME", c);
            }
            w.pair("REF_FRAME_A", &m.ref_frame_a);
            w.pair("REF_FRAME_B", &m.ref_frame_b);
            w.pair("TIME_SYSTEM", "UTC");
            w.pair("START_TIME", &epoch(&m.start_time));
            w.pair("STOP_TIME", &epoch(&m.stop_time));
            w.pair("ATTITUDE_TYPE", "QUATERNION");
            if let Some(i) = &m.interpolation {
                field("INTERPOLATION_METHOD", &i.method)?;
                w.pair("INTERPOLATION_METHOD", &i.method);
                w.pair("INTERPOLATION_DEGREE", &i.degree.to_string());
            }
            w.line("META_STOP");
            w.line("");
            w.line("DATA_START");
            for (k, s) in seg.states.iter().enumerate() {
                let q = s.quaternion.quaternion();
                if !q.coords.iter().all(|x| x.is_finite()) {
                    return Err(WriteError::NonFinite {
                        segment: si,
                        index: k,
                        what: "quaternion",
                    });
                }
                w.line(&format!(
                    "{} {} {} {} {}",
                    epoch(&s.epoch),
                    fixed(q.i, 12),
                    fixed(q.j, 12),
                    fixed(q.k, 12),
                    fixed(q.w, 12)
                ));
            }
            w.line("DATA_STOP");
        }
        Ok(w.text)
    }

    /// Read an AEM version 2.0 in KVN with quaternion data lines.
    pub fn from_kvn(text: &str) -> Result<Self, ReadError> {
        let lines = kvn::lines(text)?;
        let mut pos = 0;
        let (version, header) = Header::read(&lines, &mut pos, "CCSDS_AEM_VERS")?;
        if version != "2.0" {
            return Err(ReadError::new(
                1,
                format!(
                    "CCSDS_AEM_VERS {version}: only 2.0 is read (1.0 declares the rotation's \
                     direction and the scalar's place per file)"
                ),
            ));
        }
        let mut segments = Vec::new();
        while pos < lines.len() {
            expect_marker(&lines, &mut pos, "META_START")?;
            let (comments, f) = read_fields(&lines, &mut pos, &META_ORDER, "AEM metadata")?;
            expect_marker(&lines, &mut pos, "META_STOP")?;
            let block = "the AEM metadata";
            let (ts, tn) = f.require("TIME_SYSTEM", block)?;
            if ts != "UTC" {
                return Err(ReadError::new(
                    tn,
                    format!("TIME_SYSTEM {ts}: only UTC is read"),
                ));
            }
            let (at, an) = f.require("ATTITUDE_TYPE", block)?;
            if at != "QUATERNION" {
                return Err(ReadError::new(
                    an,
                    format!("ATTITUDE_TYPE {at}: only QUATERNION is read"),
                ));
            }
            let interpolation = match (f.get("INTERPOLATION_METHOD"), f.get("INTERPOLATION_DEGREE"))
            {
                (Some((m, _)), Some((d, dn))) => Some(crate::oem::Interpolation {
                    method: m.to_string(),
                    degree: d.parse().map_err(|_| {
                        ReadError::new(dn, format!("INTERPOLATION_DEGREE `{d}` is not an integer"))
                    })?,
                }),
                (Some((_, n)), None) => {
                    return Err(ReadError::new(
                        n,
                        "INTERPOLATION_METHOD needs INTERPOLATION_DEGREE",
                    ))
                }
                (None, _) => None,
            };
            let metadata = AemMetadata {
                comments,
                object_name: f.text("OBJECT_NAME", block)?,
                object_id: f.text("OBJECT_ID", block)?,
                center_name: match f.get("CENTER_NAME") {
                    Some(_) => Some(f.text("CENTER_NAME", block)?),
                    None => None,
                },
                ref_frame_a: f.text("REF_FRAME_A", block)?,
                ref_frame_b: f.text("REF_FRAME_B", block)?,
                start_time: f.epoch("START_TIME", block)?,
                stop_time: f.epoch("STOP_TIME", block)?,
                interpolation,
            };
            expect_marker(&lines, &mut pos, "DATA_START")?;
            let mut states: Vec<AttitudeState> = Vec::new();
            loop {
                let Some((n, line)) = lines.get(pos) else {
                    return Err(ReadError::new(0, "the message ends before DATA_STOP"));
                };
                pos += 1;
                match line {
                    Line::Bare("DATA_STOP") => break,
                    Line::Comment(_) if states.is_empty() => {}
                    Line::Bare(l) => {
                        let parts: Vec<&str> = l.split_whitespace().collect();
                        if parts.len() != 5 {
                            return Err(ReadError::new(
                                *n,
                                format!(
                                    "a QUATERNION data line is EPOCH Q1 Q2 Q3 QC, found {} items",
                                    parts.len()
                                ),
                            ));
                        }
                        let e = kvn::parse_epoch(parts[0]).map_err(|e| ReadError::new(*n, e))?;
                        let c = |k: usize| kvn::number(*n, parts[k], "quaternion");
                        let q = Quaternion::new(c(4)?, c(1)?, c(2)?, c(3)?);
                        if (q.norm() - 1.0).abs() > 1e-6 {
                            return Err(ReadError::new(
                                *n,
                                format!("the quaternion's norm is {}, not 1", q.norm()),
                            ));
                        }
                        if let Some(prev) = states.last() {
                            if e <= prev.epoch {
                                return Err(ReadError::new(*n, "epochs must increase"));
                            }
                        }
                        if e < metadata.start_time || e > metadata.stop_time {
                            return Err(ReadError::new(
                                *n,
                                "epoch outside START_TIME .. STOP_TIME",
                            ));
                        }
                        states.push(AttitudeState {
                            epoch: e,
                            quaternion: UnitQuaternion::from_quaternion(q),
                        });
                    }
                    other => {
                        return Err(ReadError::new(
                            *n,
                            format!("{} in the data section", kvn::show(other)),
                        ))
                    }
                }
            }
            if states.is_empty() {
                return Err(ReadError::new(f.start_line, "a segment has no data lines"));
            }
            segments.push(AemSegment { metadata, states });
        }
        if segments.is_empty() {
            return Err(ReadError::new(0, "no segment (META_START)"));
        }
        Ok(Aem { header, segments })
    }
}
