//! Offline simulation of a scenario (`armhil sim`): plant and controller in one process, one
//! period after the other, as fast as possible. Rows, CSV and summaries are [`crate::record`]'s,
//! plots [`crate::plot`]'s.

mod run;

pub use run::{simulate, SimLoop};
