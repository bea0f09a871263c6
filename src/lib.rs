//! armhil: a hardware-in-the-loop simulator for robot arms.
//!
//! From the bottom: an immutable robot description ([`model`]) loaded from TOML or URDF
//! ([`config`]); rigid-body dynamics as free functions over it and a preallocated workspace
//! ([`dynamics`]); the quasi-physical [`plant`] and the [`control`]lers; [`scenario`] files that
//! assemble both; the offline loop ([`sim`]), what a run leaves behind ([`record`], [`plot`]);
//! the wire ([`wire`], [`transport`], [`timing`]) and the two HIL processes ([`hil`]).

pub mod config;
pub mod console;
pub mod control;
pub mod dispatch;
pub mod dynamics;
pub mod eval;
pub mod exit_code;
pub mod ffi;
pub mod friction;
pub mod hil;
pub mod hil_args;
pub mod model;
pub mod plant;
pub mod plot;
pub mod record;
pub mod rng;
pub mod scenario;
pub mod sim;
pub mod timing;
pub mod transport;
pub mod view;
pub mod wire;
