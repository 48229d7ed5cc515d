//! (being written)
#![allow(missing_docs)]
/// tmp
#[derive(Debug)]
pub struct EFlesh;
/// tmp
#[derive(Debug)]
pub struct EFleshParams;
