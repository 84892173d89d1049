//! The Orbit Ephemeris Message, CCSDS 502.0-B-3 (ODM version 3.0) §5, in KVN.
//!
//! A message holds one object's header and one or more segments (metadata, then state data
//! lines `EPOCH X Y Z X_DOT Y_DOT Z_DOT` in km and km/s). The API is in SI (m, m/s); the
//! text is in km with 9 decimals (1 µm) and km/s with 12 decimals (1 nm/s), 16 digits or fewer
//! for positions up to 10⁷ km. `TIME_SYSTEM` is always `UTC`.
//!
//! The reader ([`Oem::from_kvn`]) is strict about what it reads: keywords of table 5-3 in its
//! order, once each; `TIME_SYSTEM = UTC` only; data lines of 6 or 9 numbers (accelerations
//! are read and dropped); no covariance blocks.

use nalgebra::Vector3;
use rvdock::time::UtcEpoch;

use crate::kvn::{
    self, check_comment, check_text, epoch, expect_marker, fixed, read_fields, Header, Line,
    ReadError, Writer,
};

/// `CCSDS_OEM_VERS` written.
pub const OEM_VERSION: &str = "3.0";

/// Recommended interpolation of a segment (`INTERPOLATION`, `INTERPOLATION_DEGREE`).
#[derive(Debug, Clone, PartialEq)]
pub struct Interpolation {
    /// `HERMITE`, `LAGRANGE`, `LINEAR`.
    pub method: String,
    /// Degree.
    pub degree: u32,
}

/// OEM metadata (table 5-3); `TIME_SYSTEM = UTC`.
#[derive(Debug, Clone, PartialEq)]
pub struct OemMetadata {
    /// `COMMENT` lines after `META_START`.
    pub comments: Vec<String>,
    /// `OBJECT_NAME`.
    pub object_name: String,
    /// `OBJECT_ID`.
    pub object_id: String,
    /// `CENTER_NAME`: `EARTH`, or another spacecraft's `OBJECT_ID` for a relative ephemeris.
    pub center_name: String,
    /// `REF_FRAME`: `EME2000`, or an orbit-relative frame such as `RSW_ROTATING`.
    pub ref_frame: String,
    /// `START_TIME`.
    pub start_time: UtcEpoch,
    /// `STOP_TIME`.
    pub stop_time: UtcEpoch,
    /// `INTERPOLATION` and `INTERPOLATION_DEGREE`.
    pub interpolation: Option<Interpolation>,
}

/// One ephemeris data line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateVector {
    /// Epoch.
    pub epoch: UtcEpoch,
    /// Position (m) in `REF_FRAME`, from `CENTER_NAME`.
    pub position_m: Vector3<f64>,
    /// Velocity (m/s): the time derivative of the position in `REF_FRAME`.
    pub velocity_mps: Vector3<f64>,
}

/// Metadata and its data lines.
#[derive(Debug, Clone, PartialEq)]
pub struct OemSegment {
    /// Metadata.
    pub metadata: OemMetadata,
    /// Data lines, strictly increasing in time.
    pub states: Vec<StateVector>,
}

/// An Orbit Ephemeris Message.
#[derive(Debug, Clone, PartialEq)]
pub struct Oem {
    /// Header.
    pub header: Header,
    /// Segments.
    pub segments: Vec<OemSegment>,
}

/// Why a message cannot be written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WriteError {
    /// A text field, comment or value that the standard does not allow.
    #[error("{0}")]
    Field(String),
    /// A segment without data lines.
    #[error("segment {segment}: no data lines")]
    Empty {
        /// 0-based segment.
        segment: usize,
    },
    /// Epochs not strictly increasing, or outside `START_TIME ..= STOP_TIME`.
    #[error("segment {segment}, data line {index}: {reason}")]
    Timeline {
        /// 0-based segment.
        segment: usize,
        /// 0-based data line.
        index: usize,
        /// What is wrong.
        reason: String,
    },
    /// A value that is NaN or infinite.
    #[error("segment {segment}, data line {index}: {what} is not finite")]
    NonFinite {
        /// 0-based segment.
        segment: usize,
        /// 0-based data line.
        index: usize,
        /// Which value.
        what: &'static str,
    },
}

const META_ORDER: [&str; 12] = [
    "OBJECT_NAME",
    "OBJECT_ID",
    "CENTER_NAME",
    "REF_FRAME",
    "REF_FRAME_EPOCH",
    "TIME_SYSTEM",
    "START_TIME",
    "USEABLE_START_TIME",
    "USEABLE_STOP_TIME",
    "STOP_TIME",
    "INTERPOLATION",
    "INTERPOLATION_DEGREE",
];

/// Check a segment's times: strictly increasing, inside `START_TIME ..= STOP_TIME`.
pub(crate) fn check_timeline(
    segment: usize,
    start: &UtcEpoch,
    stop: &UtcEpoch,
    epochs: impl Iterator<Item = UtcEpoch>,
) -> Result<(), WriteError> {
    let mut prev: Option<UtcEpoch> = None;
    for (index, e) in epochs.enumerate() {
        let bad = |reason: String| WriteError::Timeline {
            segment,
            index,
            reason,
        };
        if e < *start || e > *stop {
            return Err(bad(format!(
                "epoch {} is outside START_TIME {} .. STOP_TIME {}",
                epoch(&e),
                epoch(start),
                epoch(stop)
            )));
        }
        if let Some(p) = prev {
            if e <= p {
                return Err(bad(format!(
                    "epoch {} does not follow {}",
                    epoch(&e),
                    epoch(&p)
                )));
            }
        }
        prev = Some(e);
    }
    Ok(())
}

impl Oem {
    /// The message as KVN text, after checking it against the standard's rules.
    pub fn to_kvn(&self) -> Result<String, WriteError> {
        self.header.check().map_err(WriteError::Field)?;
        let mut w = Writer::default();
        self.header.write(&mut w, "CCSDS_OEM_VERS", OEM_VERSION);
        for (si, seg) in self.segments.iter().enumerate() {
            let m = &seg.metadata;
            for (key, v) in [
                ("OBJECT_NAME", &m.object_name),
                ("OBJECT_ID", &m.object_id),
                ("CENTER_NAME", &m.center_name),
                ("REF_FRAME", &m.ref_frame),
            ] {
                check_text(v).map_err(|e| WriteError::Field(format!("segment {si}: {key} {e}")))?;
            }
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
            w.pair("CENTER_NAME", &m.center_name);
            w.pair("REF_FRAME", &m.ref_frame);
            w.pair("TIME_SYSTEM", "UTC");
            w.pair("START_TIME", &epoch(&m.start_time));
            w.pair("STOP_TIME", &epoch(&m.stop_time));
            if let Some(i) = &m.interpolation {
                check_text(&i.method)
                    .map_err(|e| WriteError::Field(format!("segment {si}: INTERPOLATION {e}")))?;
                w.pair("INTERPOLATION", &i.method);
                w.pair("INTERPOLATION_DEGREE", &i.degree.to_string());
            }
            w.line("META_STOP");
            w.line("");
            for (k, s) in seg.states.iter().enumerate() {
                let finite = |v: &Vector3<f64>, what| {
                    if v.iter().all(|x| x.is_finite()) {
                        Ok(())
                    } else {
                        Err(WriteError::NonFinite {
                            segment: si,
                            index: k,
                            what,
                        })
                    }
                };
                finite(&s.position_m, "position")?;
                finite(&s.velocity_mps, "velocity")?;
                let p = s.position_m * 1e-3;
                let v = s.velocity_mps * 1e-3;
                w.line(&format!(
                    "{} {} {} {} {} {} {}",
                    epoch(&s.epoch),
                    fixed(p.x, 9),
                    fixed(p.y, 9),
                    fixed(p.z, 9),
                    fixed(v.x, 12),
                    fixed(v.y, 12),
                    fixed(v.z, 12)
                ));
            }
        }
        Ok(w.text)
    }

    /// Read an OEM in KVN (versions 2.0 and 3.0).
    pub fn from_kvn(text: &str) -> Result<Self, ReadError> {
        let lines = kvn::lines(text)?;
        let mut pos = 0;
        let (version, header) = Header::read(&lines, &mut pos, "CCSDS_OEM_VERS")?;
        if version != "2.0" && version != "3.0" {
            return Err(ReadError::new(
                1,
                format!("CCSDS_OEM_VERS {version}: only 2.0 and 3.0 are read"),
            ));
        }
        let mut segments = Vec::new();
        while pos < lines.len() {
            expect_marker(&lines, &mut pos, "META_START")?;
            let (comments, f) = read_fields(&lines, &mut pos, &META_ORDER, "OEM metadata")?;
            expect_marker(&lines, &mut pos, "META_STOP")?;
            let block = "the OEM metadata";
            let (ts, tn) = f.require("TIME_SYSTEM", block)?;
            if ts != "UTC" {
                return Err(ReadError::new(
                    tn,
                    format!("TIME_SYSTEM {ts}: only UTC is read"),
                ));
            }
            let interpolation = match (f.get("INTERPOLATION"), f.get("INTERPOLATION_DEGREE")) {
                (Some((m, _)), Some((d, dn))) => Some(Interpolation {
                    method: m.to_string(),
                    degree: d.parse().map_err(|_| {
                        ReadError::new(dn, format!("INTERPOLATION_DEGREE `{d}` is not an integer"))
                    })?,
                }),
                (Some((_, n)), None) => {
                    return Err(ReadError::new(
                        n,
                        "INTERPOLATION needs INTERPOLATION_DEGREE",
                    ))
                }
                (None, _) => None,
            };
            let metadata = OemMetadata {
                comments,
                object_name: f.text("OBJECT_NAME", block)?,
                object_id: f.text("OBJECT_ID", block)?,
                center_name: f.text("CENTER_NAME", block)?,
                ref_frame: f.text("REF_FRAME", block)?,
                start_time: f.epoch("START_TIME", block)?,
                stop_time: f.epoch("STOP_TIME", block)?,
                interpolation,
            };
            let mut states = Vec::new();
            let mut width = None;
            while let Some((n, line)) = lines.get(pos) {
                match line {
                    Line::Bare("META_START") => break,
                    Line::Bare("COVARIANCE_START") => {
                        return Err(ReadError::new(*n, "covariance blocks are not read"))
                    }
                    Line::Comment(_) if states.is_empty() => {}
                    Line::Bare(l) => {
                        let parts: Vec<&str> = l.split_whitespace().collect();
                        if parts.len() != 7 && parts.len() != 10 {
                            return Err(ReadError::new(
                                *n,
                                format!(
                                    "a data line has an epoch and 6 or 9 numbers, found {} items",
                                    parts.len()
                                ),
                            ));
                        }
                        if *width.get_or_insert(parts.len()) != parts.len() {
                            return Err(ReadError::new(*n, "data lines of different lengths"));
                        }
                        let e = kvn::parse_epoch(parts[0]).map_err(|e| ReadError::new(*n, e))?;
                        let mut x = [0.0; 6];
                        for (k, v) in x.iter_mut().enumerate() {
                            *v = kvn::number(*n, parts[k + 1], "state")? * 1e3;
                        }
                        if let Some(prev) = states.last().map(|s: &StateVector| s.epoch) {
                            if e <= prev {
                                return Err(ReadError::new(*n, "epochs must increase"));
                            }
                        }
                        if e < metadata.start_time || e > metadata.stop_time {
                            return Err(ReadError::new(
                                *n,
                                "epoch outside START_TIME .. STOP_TIME",
                            ));
                        }
                        states.push(StateVector {
                            epoch: e,
                            position_m: Vector3::new(x[0], x[1], x[2]),
                            velocity_mps: Vector3::new(x[3], x[4], x[5]),
                        });
                    }
                    other => {
                        return Err(ReadError::new(
                            *n,
                            format!("{} in the data section", kvn::show(other)),
                        ))
                    }
                }
                pos += 1;
            }
            if states.is_empty() {
                return Err(ReadError::new(f.start_line, "a segment has no data lines"));
            }
            segments.push(OemSegment { metadata, states });
        }
        if segments.is_empty() {
            return Err(ReadError::new(0, "no segment (META_START)"));
        }
        Ok(Oem { header, segments })
    }
}
