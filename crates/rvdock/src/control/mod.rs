//! The controller of one servicer: the inner stabilizing loop, the LTI error model, and the
//! outer MPC (`docs/design.md`, § The controller of one servicer).

pub mod corridor;
pub mod inner;
pub mod model;
pub mod mpc;
pub mod reference;

pub use corridor::{Corridor, CorridorSettings};
pub use inner::{InnerLoop, OwnState};
pub use model::{CostWeights, ErrorModel};
pub use mpc::{
    DriftDetection, FreeDrift, Mpc, MpcInput, MpcLayout, MpcOutcome, MpcSetup, MpcStatus,
    NavQuality, NeighbourState, NeighbourTracker, Obstacle, TrackerEvent, TrackerEvents,
};
pub use reference::{DockingReference, TargetView};
