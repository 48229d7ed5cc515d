//! The command-line and end-to-end tests, one test binary (one link of the whole
//! project instead of one per file): each module is one area, its own doc says what it checks.

mod cli;
mod common;
mod dataset;
mod export_torch;
mod parts;
mod policy_act;
mod policy_cli;
mod policy_flexitac;
mod replay;
mod reproduce;
mod train;
