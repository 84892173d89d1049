//! # rvdock-ccsds
//!
//! CCSDS Navigation Data Messages of rvdock runs, in KVN, for the astrodynamics tools that
//! read them (GMAT, Orekit, STK, Cesium through converters):
//!
//! * **OEM** — Orbit Ephemeris Message, CCSDS 502.0-B-3 (`CCSDS_OEM_VERS = 3.0`): the target's
//!   and each servicer's centre of mass in `EME2000`, `CENTER_NAME = EARTH`,
//!   `TIME_SYSTEM = UTC`; optionally each servicer relative to the target in its LVLH frame
//!   (`REF_FRAME = RSW_ROTATING`, `CENTER_NAME` = the target).
//! * **AEM** — Attitude Ephemeris Message, CCSDS 504.0-B-2 (`CCSDS_AEM_VERS = 2.0`),
//!   `ATTITUDE_TYPE = QUATERNION`, `REF_FRAME_A = EME2000`, `REF_FRAME_B = SC_BODY_1`: the
//!   quaternion that carries the EME2000 axes onto the body axes, which is the body → ECI
//!   quaternion `q_IB`, written `Q1 Q2 Q3 QC` (scalar last, as ADM 2.0 imposes). See [`aem`].
//!
//! The servicers' absolute states come from the target's orbit and their relative LVLH states
//! (`r_I = r_T + R_IO r`, `v_I = v_T + R_IO (ṙ + ω_O × r)`), with the core library's LVLH
//! frame; see [`mod@export`]. Times are SI seconds from the scenario epoch, labelled in UTC with
//! leap seconds ([`rvdock::time`]).
//!
//! Entry points: [`export::export`] (messages as text) and [`export::write_dir`] (files), from
//! a [`export::RunEphemeris`], which [`run::read_run`] reads from a finished run directory
//! (its `target.csv` records the target's ECI state) and [`RunEphemeris::from_run`] makes of a
//! run in memory; [`oem::Oem`] and [`aem::Aem`] are the typed messages, each with a writer
//! (`to_kvn`) and a strict reader (`from_kvn`).
//!
//! The KVN writer and reader are this crate's own: the subset written (two message types, one
//! data-line format each) is small, and the maintained Rust alternative (`ccsds-ndm`, 0.0.x)
//! is a pre-release with a large dependency tree whose epochs are unchecked strings.
//! Conformance is checked against independent readers (the `oem` Python package and Orekit)
//! by `.ci/ccsds-check`.
#![warn(missing_docs)]

pub mod aem;
pub mod export;
pub mod kvn;
pub mod oem;
pub mod run;

pub use aem::{Aem, AttitudeState};
pub use export::{
    export, write_dir, ExportError, ExportOptions, Message, RunEphemeris, ServicerSample,
    TargetSample,
};
pub use kvn::{Header, ReadError};
pub use oem::{Oem, StateVector, WriteError};
pub use run::{read_run, RunError};
