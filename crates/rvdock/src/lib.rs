//! # rvdock
//!
//! Decentralized guidance and control for rendezvous and docking of several servicer
//! spacecraft with one tumbling target, after Jönsson et al., "Decentralized Guidance and
//! Control for Rendezvous and Docking with a Tumbling Target using Multiple Servicers" (the
//! *paper*), as fixed by the project's SPEC.
#![warn(missing_docs)]

pub mod agent;
pub mod control;
pub mod dynamics;
pub mod math;
pub mod mc;
pub mod qp;
pub mod scenario;
pub mod sim;
