//! (being written)
#![allow(missing_docs)]
/// tmp
#[derive(Debug)]
pub struct Daimon;
/// tmp
#[derive(Debug)]
pub struct DaimonParams;
