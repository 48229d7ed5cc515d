//! The `tactx` commands: each one's arguments (clap) and the call that runs it. The binary
//! (`src/main.rs`) only parses and dispatches; everything here is library code, so the
//! commands' glue is tested like the rest.

pub mod data;
pub mod devices;
pub mod export;
pub mod learn;
pub mod policy;
pub mod probe;
pub mod tasks;

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

use crate::assets::{AssetPaths, default_dir};

/// The asset folder option every command that loads the gripper, the indentors or the
/// sensor parameters shares.
#[derive(Debug, Clone, Args)]
pub struct AssetArgs {
    /// Assets folder (gripper, indentors.toml, sensors/*.toml) [default: ./assets, else the
    /// source tree's].
    #[arg(long)]
    assets: Option<PathBuf>,
}

impl AssetArgs {
    /// The folder's files.
    pub fn paths(&self) -> AssetPaths {
        AssetPaths::new(self.assets.clone().unwrap_or_else(default_dir))
    }
}

/// Worker threads: all cores by default.
fn global_threads(threads: Option<usize>) -> Result<()> {
    use anyhow::Context;
    if let Some(n) = threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .context("--threads")?;
    }
    Ok(())
}
