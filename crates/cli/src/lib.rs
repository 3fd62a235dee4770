//! The library side of the `trifocal-servo` binary: the `serve` protocol (JSON lines in,
//! twists out), shared by the binary, its tests and its benches.

#![deny(missing_docs)]

mod serve;

pub use serve::{run_serve, ServeArgs, ServeFailure, Server, MAX_LINE_BYTES};
