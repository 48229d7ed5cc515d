//! (being written)
#![allow(missing_docs)]
/// tmp
#[derive(Debug)]
pub struct FlexiTac;
/// tmp
#[derive(Debug)]
pub struct FlexiTacParams;
