//! Where the assets live: `assets/` with the gripper URDF, the indentor catalogue and the
//! sensor parameter files.

use std::path::{Path, PathBuf};

/// The assets folder used when none is given: `./assets` if it exists, else the one in the
/// source tree this binary was built from.
pub fn default_dir() -> PathBuf {
    let local = PathBuf::from("assets");
    if local.join("indentors.toml").is_file() {
        local
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
    }
}

/// Paths of the files inside an assets folder.
#[derive(Debug, Clone)]
pub struct AssetPaths {
    /// The folder.
    pub dir: PathBuf,
}

impl AssetPaths {
    /// The assets in `dir`.
    pub fn new(dir: impl Into<PathBuf>) -> Self {
        Self { dir: dir.into() }
    }

    /// The gripper URDF.
    pub fn gripper(&self) -> PathBuf {
        self.dir.join("franka_hand.urdf")
    }

    /// The arm URDF (the Panda to its flange; the hand is composed onto it).
    pub fn arm(&self) -> PathBuf {
        self.dir.join("franka_panda.urdf")
    }

    /// The indentor catalogue.
    pub fn indentors(&self) -> PathBuf {
        self.dir.join("indentors.toml")
    }

    /// The folder of sensor parameter files.
    pub fn sensors(&self) -> PathBuf {
        self.dir.join("sensors")
    }
}
