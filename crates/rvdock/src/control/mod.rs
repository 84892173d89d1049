//! The controller of one servicer (SPEC §3): the inner stabilizing loop, the LTI error model,
//! and the outer MPC.

pub mod inner;
pub mod model;
pub mod mpc;
pub mod reference;

pub use inner::{InnerLoop, OwnState};
pub use model::ErrorModel;
pub use mpc::{Mpc, MpcOutcome, MpcSetup, MpcStatus, NeighbourState};
pub use reference::{DockingReference, TargetView};
