//! # rvdock-plot
//!
//! What people look at after a run or a campaign, drawn from its typed data: the figure set,
//! the animation, the interactive viewer and the report pages. The core library
//! ([`rvdock`]) stays free of every drawing dependency.
#![warn(missing_docs)]
