//! Shared by the integration tests (and the example, which includes `run.rs` directly).

pub mod run;
