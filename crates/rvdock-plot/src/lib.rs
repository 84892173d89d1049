//! # rvdock-plot
//!
//! What people look at after a run or a campaign, drawn from its typed data: the figure set,
//! the animation, the interactive viewer and the report pages. The core library
//! ([`rvdock`]) stays free of every drawing dependency.
#![warn(missing_docs)]

mod page;
pub mod report;
pub mod rundir;
pub mod viewer;

pub use page::PageWriteError;
pub use report::{write_mc_report, write_run_report, ReportError};
pub use rundir::{read_run_dir, RunDirError, RunFiles};
pub use viewer::{write_viewer, ViewerData, ViewerError, ViewerOptions};
