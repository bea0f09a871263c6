//! The one exit-code table of every armhil binary (`armhil`, `armhil-plant`,
//! `armhil-controller`; the C and Python examples follow it too).
//!
//! | code | meaning |
//! |---:|---|
//! | 0 | done: every check passed (HIL: deadlines met and the plant stayed sane) |
//! | 1 | the run completed or was interrupted, but failed a check: compliance below the requirement, bad or invalid torques, braked ticks, a recording or report that could not be written, a signal |
//! | 2 | bad input: config, URDF, CLI, states file, a wire peer of another version or settings |
//! | 3 | the peer died, stalled or never came |
//! | 4 | the plant diverged: its state went non-finite or beyond physical bounds, or a step had to be undone |

/// Done, every check passed.
pub const OK: u8 = 0;
/// Completed or interrupted, but a check failed.
pub const FAILED: u8 = 1;
/// Bad input.
pub const BAD_INPUT: u8 = 2;
/// The peer died, stalled or never came.
pub const PEER: u8 = 3;
/// The plant diverged.
pub const DIVERGED: u8 = 4;
