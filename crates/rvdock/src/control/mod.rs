//! The controller of one servicer (SPEC §3): the inner stabilizing loop, the LTI error model,
//! and the outer MPC.

pub mod inner;
pub mod model;
pub mod mpc;
pub mod nav;
pub mod reference;

pub use inner::{InnerLoop, OwnState};
pub use model::ErrorModel;
pub use mpc::{
    FreeDrift, Mpc, MpcOutcome, MpcSetup, MpcStatus, NeighbourState, NeighbourTracker, TrackerEvent,
};
pub use reference::{DockingReference, TargetView};
