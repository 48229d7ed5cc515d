//! The paired dataset. Its format (manifest, shards, pairing, split, contact gate) and its one
//! writer live in the `dataset` crate, re-exported here; this module adds the simulator as
//! a producer ([`generate`]). `tactx record` is the other ([`crate::record`]).

pub use ::dataset::*;

pub mod generate;
