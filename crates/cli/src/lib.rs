//! The library side of the `trifocal-servo` binary: the `serve` protocol, shared by the binary,
//! its tests and its benches.

pub mod serve;
