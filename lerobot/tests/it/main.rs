//! The LeRobot export's integration tests, one test binary: each module is one area, its
//! own doc says what it checks.

mod common;
mod export;
mod python;
