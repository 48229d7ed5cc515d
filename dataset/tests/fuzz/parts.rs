//! The merge of a dataset generated in parts ([`dataset::merge`], reading each part's
//! `part.json` with [`PartRecord::read`]) over two valid parts whose records are damaged as
//! the manifest is, given in order, swapped, one twice or one missing.
//!
//! The parts and the output are sibling folders, so a damaged shard path that climbs out of
//! a part (`../x`) names the same file from the output: the merge, which links a part's
//! shard into the output unless that is already the same file, touches nothing outside.

use std::path::PathBuf;

use dataset::manifest::{Dataset, Origin};
use dataset::pairing::Mounting;
use dataset::parts::{PART_FILE, PartRecord, PartSpec};
use dataset::writer::{DatasetWriter, TrajectoryMeta, split_of};
use proptest::collection::vec;
use proptest::prelude::*;

use super::{FRAMES, MAGNETOMETERS, ManifestEdit, config, data, edited_json, manifest_edit, put};

/// Parts of the dataset here.
const PARTS: usize = 2;

thread_local! {
    /// This test thread's two parts (folders and the bytes of their valid `part.json`) and
    /// the merge's output folder, beside them.
    static FOLDERS: (tempfile::TempDir, [Vec<u8>; PARTS]) = {
        let tmp = tempfile::tempdir().unwrap();
        let records = std::array::from_fn(|index| {
            let dir = tmp.path().join(format!("p{index}"));
            let w = DatasetWriter::open(
                &dir,
                Origin::resolved("seed = 7\n".into()),
                MAGNETOMETERS.to_vec(),
                &[],
                |_| String::new(),
            )
            .unwrap();
            let part = PartSpec { index, count: PARTS };
            let entries = Mounting::ALL
                .into_iter()
                .enumerate()
                .filter(|&(id, _)| part.holds(id as u64))
                .map(|(id, m)| {
                    let meta = TrajectoryMeta {
                        id: id as u64,
                        mounting: m,
                        object_id: 3,
                        object: "square".into(),
                        split: split_of(7, id as u64, 0.5),
                    };
                    w.write_shard(&meta, data(m, FRAMES)).unwrap()
                })
                .collect();
            w.finish_part(entries, part, Mounting::ALL.len() as u64).unwrap();
            std::fs::read(dir.join(PART_FILE)).unwrap()
        });
        (tmp, records)
    };
}

/// Which parts the merge is given, by index.
fn given() -> impl Strategy<Value = Vec<usize>> {
    prop_oneof![
        4 => Just(vec![0, 1]),
        1 => Just(vec![1, 0]),
        1 => Just(vec![0, 0, 1]),
        1 => Just(vec![1]),
    ]
}

/// Writes each part's record (`records[k]`, part k) and merges the parts `given` into the
/// output folder (its manifest removed first): an error that starts with the file or folder
/// it names, or a manifest of every trajectory once, in id order, each shard
/// in the output of its size, that the dataset reader opens or refuses with a clean error.
pub(crate) fn merge_parts(
    records: &[Vec<u8>; PARTS],
    given: &[usize],
) -> Result<(), TestCaseError> {
    let root: PathBuf = FOLDERS.with(|(tmp, _)| tmp.path().to_path_buf());
    let dirs: Vec<PathBuf> = (0..PARTS).map(|k| root.join(format!("p{k}"))).collect();
    for (dir, bytes) in dirs.iter().zip(records) {
        put(&dir.join(PART_FILE), bytes);
    }
    let out = root.join("out");
    let _ = std::fs::remove_file(out.join("manifest.json"));
    let parts: Vec<PathBuf> = given.iter().map(|&k| dirs[k].clone()).collect();
    let m = match dataset::merge(&out, &parts) {
        Err(e) => {
            // (Not always one line, as `DatasetError` says: a field name with an escaped
            // newline, `"co\ntact"`, is quoted as it is.)
            let msg = e.to_string();
            prop_assert!(
                msg.starts_with(&format!("{}: ", e.path().display())),
                "{}",
                msg
            );
            return Ok(());
        }
        Ok(m) => m,
    };
    for (k, t) in m.trajectories.iter().enumerate() {
        prop_assert_eq!(t.id, k as u64);
        prop_assert_eq!(
            std::fs::metadata(out.join(&t.shard)).unwrap().len(),
            t.bytes
        );
    }
    let path = out.join("manifest.json");
    prop_assert!(path.exists());
    if let Err(e) = Dataset::open(&out) {
        super::check_error(&e, &path)?;
    }
    Ok(())
}

fn valid_records() -> [Vec<u8>; PARTS] {
    FOLDERS.with(|(_, r)| r.clone())
}

/// Part `k`'s record read back from its folder (for the tests below).
fn record(k: usize) -> PartRecord {
    let root: PathBuf = FOLDERS.with(|(tmp, _)| tmp.path().to_path_buf());
    PartRecord::read(&root.join(format!("p{k}"))).unwrap()
}

fn out_dir() -> PathBuf {
    FOLDERS.with(|(tmp, _)| tmp.path().join("out"))
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn merge_over_damaged_part_records(
        edits in vec((0..PARTS, manifest_edit()), 1..4),
        given in given(),
    ) {
        let mut records = valid_records();
        for (k, e) in &edits {
            records[*k] = edited_json(&records[*k], std::slice::from_ref::<ManifestEdit>(e));
        }
        merge_parts(&records, &given)?;
    }
}

#[test]
fn valid_parts_merge_into_a_dataset_that_opens() {
    merge_parts(&valid_records(), &[1, 0]).unwrap();
    let ds = Dataset::open(&out_dir()).unwrap();
    assert_eq!(ds.manifest.trajectories.len(), Mounting::ALL.len());
    assert_eq!(
        record(1).part,
        PartSpec {
            index: 1,
            count: PARTS
        }
    );
}

/// Found by `merge_over_damaged_part_records` (a 10^6-case run, after 112,133 cases): a part
/// whose preset hash is not ASCII (`"config_sha256": "😀0é😀λ"`, 15 bytes), merged with a
/// part of another hash, panicked quoting the hash's first 12 bytes, inside the emoji.
#[test]
fn a_part_of_another_preset_with_a_hash_that_is_not_ascii_is_named() {
    let mut records = valid_records();
    let mut v: serde_json::Value = serde_json::from_slice(&records[0]).unwrap();
    // 13 characters, 25 bytes: the message quotes the first 12.
    v["manifest"]["config_sha256"] = format!("a{}", "é".repeat(12)).into();
    records[0] = serde_json::to_vec(&v).unwrap();
    let root: PathBuf = FOLDERS.with(|(tmp, _)| tmp.path().to_path_buf());
    for (k, bytes) in records.iter().enumerate() {
        put(&root.join(format!("p{k}")).join(PART_FILE), bytes);
    }
    let parts = [root.join("p0"), root.join("p1")];
    let err = dataset::merge(&out_dir(), &parts).unwrap_err().to_string();
    assert!(
        err.starts_with(&format!("{}: ", parts[1].join(PART_FILE).display())),
        "{err}"
    );
    let quoted = format!("vs a{})", "é".repeat(11));
    assert!(
        err.contains("other settings") && err.contains(&quoted),
        "{err}"
    );
}
