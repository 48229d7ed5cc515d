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

    /// The SHA-256 (hex) of each file of `files` (paths inside the folder) and of every file
    /// in the sensor folder when `with_sensors`, keyed by its path relative to the folder:
    /// the assets' part of a stage's identity ([`dataset::Origin`]).
    pub fn digests(
        &self,
        files: &[PathBuf],
        with_sensors: bool,
    ) -> anyhow::Result<std::collections::BTreeMap<String, String>> {
        use anyhow::Context;
        let mut all = files.to_vec();
        if with_sensors {
            let dir = self.sensors();
            for e in std::fs::read_dir(&dir)
                .with_context(|| format!("{}: cannot list", dir.display()))?
            {
                let path = e?.path();
                if path.is_file() {
                    all.push(path);
                }
            }
        }
        all.iter()
            .map(|path| {
                let bytes = std::fs::read(path)
                    .with_context(|| format!("{}: cannot read", path.display()))?;
                let key = path.strip_prefix(&self.dir).unwrap_or(path);
                let key = key.to_string_lossy().replace('\\', "/");
                Ok((key, dataset::writer::sha256_hex(&bytes)))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn digests_follow_the_bytes_of_each_file_and_name_it_inside_the_folder() {
        let tmp = tempfile::tempdir().unwrap();
        let paths = AssetPaths::new(tmp.path());
        std::fs::create_dir(paths.sensors()).unwrap();
        std::fs::write(paths.indentors(), "a").unwrap();
        std::fs::write(paths.sensors().join("daimon.toml"), "b").unwrap();
        let d = paths.digests(&[paths.indentors()], true).unwrap();
        let keys: Vec<&str> = d.keys().map(String::as_str).collect();
        assert_eq!(keys, ["indentors.toml", "sensors/daimon.toml"]);
        // SHA-256 of "a".
        assert_eq!(
            d["indentors.toml"],
            "ca978112ca1bbdcafac231b39a23dc4da786eff8147c4e72b9807785afee48bb"
        );
        std::fs::write(paths.sensors().join("daimon.toml"), "c").unwrap();
        let e = paths.digests(&[paths.indentors()], true).unwrap();
        assert_eq!(d["indentors.toml"], e["indentors.toml"]);
        assert_ne!(d["sensors/daimon.toml"], e["sensors/daimon.toml"]);
        let err = paths.digests(&[paths.gripper()], false).unwrap_err();
        assert!(
            format!("{err:#}").contains("franka_hand.urdf: cannot read"),
            "{err:#}"
        );
    }
}
