//! armhil: a hardware-in-the-loop simulator for robot arms.
//!
//! The crate is split into an immutable robot description ([`model`]), free functions that
//! compute rigid-body dynamics over that description and a preallocated workspace
//! ([`dynamics`]), and loaders that build a validated model from TOML or URDF ([`config`]).

pub mod config;
pub mod console;
pub mod control;
pub mod dynamics;
pub mod eval;
pub mod exit_code;
pub mod ffi;
pub mod friction;
pub mod hil;
pub mod hil_args;
pub mod model;
pub mod plant;
pub mod record;
pub mod rng;
pub mod sim;
pub mod timing;
pub mod transport;
pub mod wire;
