//! A dataset generated in parts, one per machine of an array job, and merged into one.
//!
//! `tactx generate --shard K/N` writes the trajectories of part K (0-based) of N into its own
//! folder: their shards, and `part.json` ([`PartRecord`]) instead of `manifest.json`, so a
//! part is never mistaken for a whole dataset. [`merge`] checks that N parts of one preset
//! are all there, none twice, and that together they hold every trajectory exactly once; it
//! links their shards into the merged folder (hard links, symbolic links across file
//! systems: nothing is copied) and writes the one manifest, last. The merged folder equals
//! an unsharded run's file for file, because every trajectory depends only on (seed, id) and
//! the manifest lists the trajectories in id order.

use std::path::{Path, PathBuf};
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use crate::DatasetError;
use crate::manifest::Manifest;

/// The format tag of `part.json`.
pub const PART_FORMAT: &str = "tactx-dataset-part/1";

/// The file a part writes instead of `manifest.json`.
pub const PART_FILE: &str = "part.json";

/// Which part of an array job a process generates: `index` (0-based) of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct PartSpec {
    /// This part, from 0 to `count - 1` (a Slurm array index, a Kubernetes completion index).
    pub index: usize,
    /// How many parts the trajectories are split into.
    pub count: usize,
}

impl PartSpec {
    /// The whole dataset as one part.
    pub const WHOLE: Self = Self { index: 0, count: 1 };

    /// Whether trajectory `id` belongs to this part. Ids are dealt round-robin, so every
    /// part gets the same share of each mounting (the mountings differ in cost).
    pub fn holds(&self, id: u64) -> bool {
        id % self.count as u64 == self.index as u64
    }
}

impl FromStr for PartSpec {
    type Err = String;

    /// `K/N`, e.g. `0/3`, `2/3`.
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || format!("expected K/N with 0 <= K < N (e.g. 0/4), got `{s}`");
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = k.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Self { index, count })
    }
}

impl std::fmt::Display for PartSpec {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

/// `part.json`: one part's trajectories, with what the merge needs to check the parts against
/// each other.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartRecord {
    /// [`PART_FORMAT`].
    pub format: String,
    /// Which part this is.
    pub part: PartSpec,
    /// How many trajectories the whole dataset has (ids 0 to `total - 1`).
    pub total: u64,
    /// The manifest this part contributes: the header, and its own trajectories in id order.
    pub manifest: Manifest,
}

impl PartRecord {
    /// Writes it as `dir/part.json`, atomically (a part's last write).
    pub fn write(&self, dir: &Path) -> Result<(), DatasetError> {
        let path = dir.join(PART_FILE);
        let text = serde_json::to_string(self).expect("a part record serializes");
        crate::atomic::write(&path, text.as_bytes())
            .map_err(|e| DatasetError::output(path, format!("cannot write: {e}")))
    }

    /// Reads `dir/part.json`; errors name the file and the field.
    pub fn read(dir: &Path) -> Result<Self, DatasetError> {
        let path = dir.join(PART_FILE);
        let bad = |what: String| DatasetError::manifest(path.clone(), what);
        let text = std::fs::read_to_string(&path).map_err(|e| {
            let hint = if dir.join("manifest.json").exists() {
                " (the folder holds a whole dataset, not a part of one)"
            } else {
                " (is it the output of `tactx generate --shard K/N`?)"
            };
            bad(format!("cannot read: {e}{hint}"))
        })?;
        let de = &mut serde_json::Deserializer::from_str(&text);
        let record: Self = serde_path_to_error::deserialize(de)
            .map_err(|e| bad(format!("field `{}`: {}", e.path(), e.inner())))?;
        if record.format != PART_FORMAT {
            return Err(bad(format!(
                "field `format`: expected \"{PART_FORMAT}\", got \"{}\"",
                record.format
            )));
        }
        if record.part.count == 0 || record.part.index >= record.part.count {
            return Err(bad(format!("field `part`: {} is not a part", record.part)));
        }
        for t in &record.manifest.trajectories {
            if !record.part.holds(t.id) || t.id >= record.total {
                return Err(bad(format!(
                    "trajectory {} does not belong to part {} of {} trajectories",
                    t.id, record.part, record.total
                )));
            }
        }
        Ok(record)
    }
}

/// Merges the parts in `parts` into `out` (see the module documentation) and returns the
/// merged manifest. Refuses parts of different presets or part counts, a part given twice,
/// a missing part, a trajectory missing or listed twice, a shard missing or of the wrong
/// size, and an `out` that already holds another dataset. Nothing is written before every
/// check has passed; the manifest is written last.
pub fn merge(out: &Path, parts: &[PathBuf]) -> Result<Manifest, DatasetError> {
    let out_err = |what: String| DatasetError::output(out.to_path_buf(), what);
    let Some(first_dir) = parts.first() else {
        return Err(out_err("no parts to merge".into()));
    };
    let records: Vec<PartRecord> = parts
        .iter()
        .map(|p| PartRecord::read(p))
        .collect::<Result<_, _>>()?;
    let first = &records[0];
    let count = first.part.count;
    let mut seen: Vec<Option<&Path>> = vec![None; count];
    for (dir, r) in parts.iter().zip(&records) {
        let bad = |what: String| DatasetError::manifest(dir.join(PART_FILE), what);
        if r.manifest.config_sha256 != first.manifest.config_sha256 {
            return Err(bad(format!(
                "comes from other settings than {} (identity {} vs {})",
                first_dir.display(),
                short(&r.manifest.config_sha256),
                short(&first.manifest.config_sha256)
            )));
        }
        if r.part.count != count || r.total != first.total {
            return Err(bad(format!(
                "is part {} of {} trajectories, {} is part {} of {}",
                r.part,
                r.total,
                first_dir.display(),
                first.part,
                first.total
            )));
        }
        if r.manifest.eflesh_magnetometers != first.manifest.eflesh_magnetometers
            || r.manifest.channels != first.manifest.channels
            || r.manifest.rotation != first.manifest.rotation
            || r.manifest.format != first.manifest.format
        {
            return Err(bad(format!(
                "its manifest header differs from {}'s",
                first_dir.display()
            )));
        }
        if let Some(other) = seen[r.part.index].replace(dir) {
            return Err(bad(format!(
                "part {} is given twice (also {})",
                r.part,
                other.display()
            )));
        }
    }
    if let Some(k) = seen.iter().position(Option::is_none) {
        return Err(out_err(format!(
            "part {k}/{count} is missing from the parts given"
        )));
    }
    // Every trajectory exactly once, each from its part, its shard on disk whole.
    let mut entries: Vec<(&Path, &crate::TrajectoryEntry)> = parts
        .iter()
        .zip(&records)
        .flat_map(|(d, r)| {
            r.manifest
                .trajectories
                .iter()
                .map(move |t| (d.as_path(), t))
        })
        .collect();
    entries.sort_by_key(|(_, t)| t.id);
    for (k, (dir, t)) in entries.iter().enumerate() {
        if t.id != k as u64 {
            let what = if t.id < k as u64 {
                format!("trajectory {} is listed twice", t.id)
            } else {
                format!(
                    "trajectory {k} is missing (part {} did not finish?)",
                    PartSpec {
                        index: k % count,
                        count
                    }
                )
            };
            return Err(DatasetError::manifest(dir.join(PART_FILE), what));
        }
        let shard = dir.join(&t.shard);
        match std::fs::metadata(&shard) {
            Ok(m) if m.len() == t.bytes => {}
            Ok(m) => {
                return Err(DatasetError::shard(
                    shard,
                    format!("has {} bytes, its part lists {}", m.len(), t.bytes),
                ));
            }
            Err(e) => return Err(DatasetError::shard(shard, format!("cannot read: {e}"))),
        }
    }
    if (entries.len() as u64) < first.total {
        let t = entries.len() as u64;
        return Err(out_err(format!(
            "trajectory {t} is missing (part {} did not finish?)",
            PartSpec {
                index: (t % count as u64) as usize,
                count
            }
        )));
    }
    if out.join("manifest.json").exists() {
        let ds = crate::manifest::Dataset::open(out)?;
        if ds.manifest.config_sha256 != first.manifest.config_sha256 {
            return Err(out_err(
                "holds a dataset of other settings; choose another --out".into(),
            ));
        }
    }
    // Link, then the manifest.
    std::fs::create_dir_all(out.join("shards"))
        .map_err(|e| out_err(format!("cannot create shards/: {e}")))?;
    for (dir, t) in &entries {
        link(&dir.join(&t.shard), &out.join(&t.shard))?;
    }
    let mut manifest = first.manifest.clone();
    manifest.trajectories = entries.into_iter().map(|(_, t)| t.clone()).collect();
    manifest.write(out)?;
    Ok(manifest)
}

/// The first 12 hex digits of a hash, for messages: its first 12 characters, since a
/// damaged record's hash can be any text (cut at byte 12, a multi-byte character panicked).
pub(crate) fn short(sha: &str) -> &str {
    sha.char_indices()
        .nth(12)
        .map_or(sha, |(end, _)| &sha[..end])
}

/// Makes `to` name the file `from`: kept if it already is that file, else a hard link, else
/// (another file system) a symbolic link to `from`'s absolute path.
fn link(from: &Path, to: &Path) -> Result<(), DatasetError> {
    let fail = |what: String| DatasetError::output(to.to_path_buf(), what);
    if same_file(from, to) {
        return Ok(());
    }
    if std::fs::symlink_metadata(to).is_ok() {
        std::fs::remove_file(to).map_err(|e| fail(format!("cannot replace: {e}")))?;
    }
    if std::fs::hard_link(from, to).is_ok() {
        return Ok(());
    }
    let target = std::fs::canonicalize(from)
        .map_err(|e| DatasetError::shard(from.to_path_buf(), format!("cannot resolve: {e}")))?;
    symlink(&target, to).map_err(|e| fail(format!("cannot link to {}: {e}", target.display())))
}

#[cfg(unix)]
fn same_file(a: &Path, b: &Path) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (std::fs::metadata(a), std::fs::metadata(b)) {
        (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
        _ => false,
    }
}

#[cfg(not(unix))]
fn same_file(a: &Path, b: &Path) -> bool {
    match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

#[cfg(unix)]
fn symlink(target: &Path, link: &Path) -> std::io::Result<()> {
    std::os::unix::fs::symlink(target, link)
}

#[cfg(windows)]
fn symlink(target: &Path, link: &Path) -> std::io::Result<()> {
    std::os::windows::fs::symlink_file(target, link)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn part_specs_parse_and_deal_every_id_once() {
        assert_eq!(
            "2/3".parse::<PartSpec>().unwrap(),
            PartSpec { index: 2, count: 3 }
        );
        for bad in ["3/3", "0/0", "1", "a/2", "-1/2", ""] {
            assert!(bad.parse::<PartSpec>().is_err(), "{bad}");
        }
        let parts: Vec<PartSpec> = (0..4).map(|index| PartSpec { index, count: 4 }).collect();
        for id in 0..100u64 {
            assert_eq!(parts.iter().filter(|p| p.holds(id)).count(), 1, "{id}");
        }
        assert!((0..10).all(|id| PartSpec::WHOLE.holds(id)));
    }
}
