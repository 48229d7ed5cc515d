//! The readers over damaged files: the manifest reader over arbitrary bytes and over valid
//! manifests with bits flipped, cut short, fields deleted, renamed or of the wrong type; the
//! shard reader over valid shards cut short, with bytes of the safetensors header or of the
//! data changed, the header's length field changed, or the header's JSON edited; the
//! demonstrations reader over a folder whose `demos.json` and episode file are damaged so
//! (`demos`); the merge of a dataset's parts over damaged `part.json` records (`parts`).
//! Either a clean error that names the file, or a value that passes the reader's own checks
//! and whose every accessor works: never a panic.
//!
//! Cases per harness: `TACTX_FUZZ_CASES` (default 200, the fast run CI does). A long run
//! (each case writes its file under `TMPDIR`):
//!
//! ```text
//! TACTX_FUZZ_CASES=1000000 cargo test --release -p dataset --test fuzz
//! ```
//!
//! A failing case is shrunk and its seed saved to `main.proptest-regressions` beside this
//! file, or for the modules' harnesses to `../proptest-regressions/{demos,parts}.txt`
//! (proptest's default), to be checked in with the fix and replayed before new cases.

use std::cell::RefCell;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use dataset::DatasetError;
use dataset::manifest::{Dataset, FORMAT, Manifest, Origin};
use dataset::pairing::Mounting;
use dataset::shard::{self, Shard, ShardData};
use dataset::writer::{DatasetWriter, TrajectoryMeta, split_of};
use proptest::collection::vec;
use proptest::prelude::*;
use proptest::sample::Index;
use sensor_models::observation::{DAIMON_SIZE, EFLESH_CHANNELS, FLEXITAC_COLS, FLEXITAC_ROWS};
use sensor_models::{
    DaimonObservation, EFleshObservation, FlexiTacObservation, Observation, SensorKind,
};
use serde_json::Value;

/// The proptest settings of every harness here: `TACTX_FUZZ_CASES` cases (default 200).
fn config() -> ProptestConfig {
    let cases = match std::env::var("TACTX_FUZZ_CASES") {
        Ok(v) => v
            .trim()
            .parse()
            .unwrap_or_else(|_| panic!("TACTX_FUZZ_CASES must be a count, got {v:?}")),
        Err(_) => 200,
    };
    ProptestConfig {
        cases,
        ..ProptestConfig::default()
    }
}

const MAGNETOMETERS: [[f64; 2]; 5] = [
    [0.0, 0.0],
    [-0.008, -0.008],
    [0.008, -0.008],
    [-0.008, 0.008],
    [0.008, 0.008],
];

/// Frames of every valid shard here.
const FRAMES: usize = 2;

fn obs(kind: SensorKind, k: usize) -> Observation {
    let v = k as f32 + 1.0;
    match kind {
        SensorKind::Daimon => Observation::Daimon(DaimonObservation {
            image: (0..DAIMON_SIZE * DAIMON_SIZE * 3)
                .map(|i| ((i % 97) as f32 - 48.0) * 1e-3 * v)
                .collect(),
        }),
        SensorKind::EFlesh => Observation::EFlesh(EFleshObservation {
            field_ut: std::array::from_fn(|c| c as f32 * 10.0 * v - 70.0),
        }),
        SensorKind::FlexiTac => Observation::FlexiTac(FlexiTacObservation {
            raw: (0..FLEXITAC_ROWS * FLEXITAC_COLS)
                .map(|i| ((i + k) % 256) as u8)
                .collect(),
            pressure: (0..FLEXITAC_ROWS * FLEXITAC_COLS)
                .map(|i| (i as f32 / 191.0) * 0.5 * v)
                .collect(),
        }),
    }
}

fn data(m: Mounting, frames: usize) -> ShardData {
    ShardData {
        sensors: [m.left, m.right],
        time: (0..frames).map(|k| k as f64 / 30.0).collect(),
        opening: vec![0.02; frames],
        grasp_force: vec![3.0; frames],
        normal_force: vec![[1.0, 2.0]; frames],
        indentor_pose: vec![[0.5; 7]; frames],
        pad_poses: vec![[[0.0; 7]; 2]; frames],
        contact: (0..frames).map(|k| k > 0).collect(),
        obs: [
            (0..frames).map(|k| obs(m.left, k)).collect(),
            (0..frames).map(|k| obs(m.right, k)).collect(),
        ],
        config_sha256: "0123abcd".into(),
    }
}

/// The text of a valid manifest: one trajectory per mounting, written by the writer.
fn valid_manifest() -> &'static [u8] {
    static TEXT: OnceLock<Vec<u8>> = OnceLock::new();
    TEXT.get_or_init(|| {
        let tmp = tempfile::tempdir().unwrap();
        let w = DatasetWriter::open(
            tmp.path(),
            Origin::resolved("seed = 7\n".into()),
            MAGNETOMETERS.to_vec(),
            &[],
            |_| String::new(),
        )
        .unwrap();
        let entries = Mounting::ALL
            .into_iter()
            .enumerate()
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
        w.finish(entries).unwrap();
        std::fs::read(tmp.path().join("manifest.json")).unwrap()
    })
}

/// The bytes of a valid shard of each mounting (index into `Mounting::ALL`).
fn valid_shards() -> &'static [Vec<u8>] {
    static SHARDS: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    SHARDS.get_or_init(|| {
        Mounting::ALL
            .iter()
            .map(|&m| shard::serialize(&data(m, FRAMES)).unwrap())
            .collect()
    })
}

thread_local! {
    /// This test thread's scratch folder (proptest runs a test's cases on one thread).
    static SCRATCH: RefCell<Option<tempfile::TempDir>> = const { RefCell::new(None) };
}

fn scratch() -> PathBuf {
    SCRATCH.with(|s| {
        s.borrow_mut()
            .get_or_insert_with(|| tempfile::tempdir().unwrap())
            .path()
            .to_path_buf()
    })
}

/// Puts `bytes` at `path` as a new file. (Overwriting one in place makes ext4 flush it to
/// disk on close, a few milliseconds a case.)
fn put(path: &Path, bytes: &[u8]) {
    let _ = std::fs::remove_file(path);
    std::fs::write(path, bytes).unwrap();
}

mod demos;
mod edits;
mod parts;

use edits::*;

/// An edit of a manifest: of its bytes, or of its JSON (when it still parses).
#[derive(Debug, Clone)]
enum ManifestEdit {
    Bytes(ByteEdit),
    Json(JsonEdit),
}

fn manifest_edit() -> impl Strategy<Value = ManifestEdit> {
    prop_oneof![
        1 => byte_edit().prop_map(ManifestEdit::Bytes),
        2 => json_edit().prop_map(ManifestEdit::Json),
    ]
}

fn edited_manifest(edits: &[ManifestEdit]) -> Vec<u8> {
    edited_json(valid_manifest(), edits)
}

/// `base` (a JSON file) with `edits` applied in turn.
fn edited_json(base: &[u8], edits: &[ManifestEdit]) -> Vec<u8> {
    let mut bytes = base.to_vec();
    for e in edits {
        match e {
            ManifestEdit::Bytes(b) => apply_bytes(&mut bytes, b),
            ManifestEdit::Json(j) => {
                if let Ok(mut v) = serde_json::from_slice::<Value>(&bytes) {
                    apply_json(&mut v, j);
                    bytes = serde_json::to_vec(&v).unwrap();
                }
            }
        }
    }
    bytes
}

// ---- What a reader may answer ------------------------------------------------------------

/// A clean error: about `path`, a damaged input, its message starting with the file.
fn check_error(e: &DatasetError, path: &Path) -> Result<(), TestCaseError> {
    prop_assert_eq!(e.path(), path);
    prop_assert!(e.is_damaged_input(), "{}", e);
    let msg = e.to_string();
    prop_assert!(msg.starts_with(&format!("{}: ", path.display())), "{}", msg);
    Ok(())
}

/// Writes `bytes` as the manifest of the scratch folder and opens it: a clean error or a
/// manifest that passes the reader's checks, with a working rotation, that reads back the
/// same when written again.
fn open_manifest(bytes: &[u8]) -> Result<(), TestCaseError> {
    let dir = scratch();
    let path = dir.join("manifest.json");
    put(&path, bytes);
    let ds = match Dataset::open(&dir) {
        Err(e) => return check_error(&e, &path),
        Ok(ds) => ds,
    };
    let m = &ds.manifest;
    prop_assert_eq!(m.format.as_str(), FORMAT);
    for t in &m.trajectories {
        prop_assert!(t.left != t.right);
        let mounting = Mounting {
            left: t.left,
            right: t.right,
        };
        prop_assert_eq!(mounting.pair(), t.pair);
        prop_assert_eq!(mounting.label(), t.mounting.as_str());
        prop_assert!(!t.time.is_empty() && t.time.len() == t.contact.len());
        prop_assert!(!t.shard.contains("..") && Path::new(&t.shard).is_relative());
    }
    // The load-time rotation is a half turn: applied twice, it gives back what it turned.
    let r = ds.rotation();
    for kind in SensorKind::ALL {
        let o = obs(kind, 1);
        prop_assert_eq!(r.apply(&r.apply(&o)), o, "{:?}", kind);
    }
    let again: Manifest = serde_json::from_str(&serde_json::to_string(m).unwrap()).unwrap();
    prop_assert_eq!(&again, m);
    Ok(())
}

/// How a shard is damaged.
#[derive(Debug, Clone)]
enum ShardEdit {
    /// Cut short.
    Truncate(Index),
    /// A bit of the safetensors header flipped.
    HeaderBit(Index, u8),
    /// A byte of the header set.
    HeaderByte(Index, u8),
    /// A bit of the tensor data flipped.
    DataBit(Index, u8),
    /// The header length field (the first 8 bytes) set.
    HeaderLen(u64),
    /// The header length field moved by a little.
    HeaderLenBy(i64),
    /// The header's JSON edited and written back (with its new length).
    Header(JsonEdit),
}

fn shard_edit() -> impl Strategy<Value = ShardEdit> {
    prop_oneof![
        1 => any::<Index>().prop_map(ShardEdit::Truncate),
        2 => (any::<Index>(), 0u8..8).prop_map(|(i, b)| ShardEdit::HeaderBit(i, b)),
        2 => (any::<Index>(), json_byte()).prop_map(|(i, b)| ShardEdit::HeaderByte(i, b)),
        1 => (any::<Index>(), 0u8..8).prop_map(|(i, b)| ShardEdit::DataBit(i, b)),
        1 => prop_oneof![
            Just(0u64),
            Just(u64::MAX),
            Just(100_000_001),
            any::<u64>()
        ]
        .prop_map(ShardEdit::HeaderLen),
        1 => (-16i64..16).prop_map(ShardEdit::HeaderLenBy),
        4 => json_edit().prop_map(ShardEdit::Header),
    ]
}

/// The header's length as the file says it, if the file has that many bytes.
fn header_len(bytes: &[u8]) -> Option<usize> {
    let n = u64::from_le_bytes(bytes.get(..8)?.try_into().unwrap());
    let n = usize::try_from(n).ok()?;
    (n <= bytes.len() - 8).then_some(n)
}

fn apply_shard(bytes: &mut Vec<u8>, e: &ShardEdit) {
    let n = header_len(bytes);
    match e {
        ShardEdit::Truncate(i) => {
            let k = i.index(bytes.len() + 1);
            bytes.truncate(k);
        }
        ShardEdit::HeaderBit(i, b) => {
            if let Some(n @ 1..) = n {
                bytes[8 + i.index(n)] ^= 1 << b;
            }
        }
        ShardEdit::HeaderByte(i, b) => {
            if let Some(n @ 1..) = n {
                bytes[8 + i.index(n)] = *b;
            }
        }
        ShardEdit::DataBit(i, b) => {
            if let Some(n) = n.filter(|&n| bytes.len() > 8 + n) {
                let k = 8 + n + i.index(bytes.len() - 8 - n);
                bytes[k] ^= 1 << b;
            }
        }
        ShardEdit::HeaderLen(v) => {
            if bytes.len() >= 8 {
                bytes[..8].copy_from_slice(&v.to_le_bytes());
            }
        }
        ShardEdit::HeaderLenBy(d) => {
            if bytes.len() >= 8 {
                let v = u64::from_le_bytes(bytes[..8].try_into().unwrap()).wrapping_add(*d as u64);
                bytes[..8].copy_from_slice(&v.to_le_bytes());
            }
        }
        ShardEdit::Header(j) => {
            let Some(n) = n else { return };
            let Ok(mut v) = serde_json::from_slice::<Value>(&bytes[8..8 + n]) else {
                return;
            };
            apply_json(&mut v, j);
            let header = serde_json::to_vec(&v).unwrap();
            let mut out = (header.len() as u64).to_le_bytes().to_vec();
            out.extend(&header);
            out.extend(&bytes[8 + n..]);
            *bytes = out;
        }
    }
}

/// What the reader is told of the shard (a manifest that disagrees with the file, sometimes).
#[derive(Debug, Clone)]
struct Claim {
    /// Frames more (or fewer) than the shard holds.
    frames: i64,
    /// Another mounting's sensors.
    sensors: Option<usize>,
    /// The size the valid file had, not the damaged one's.
    original_size: bool,
}

fn claim() -> impl Strategy<Value = Claim> {
    (
        prop_oneof![8 => Just(0i64), 1 => -1i64..=1],
        prop_oneof![8 => Just(None), 1 => (0..Mounting::ALL.len()).prop_map(Some)],
        prop::bool::weighted(0.1),
    )
        .prop_map(|(frames, sensors, original_size)| Claim {
            frames,
            sensors,
            original_size,
        })
}

/// Writes `bytes` as a shard of the scratch folder and opens it as `claim` says the manifest
/// describes it: a clean error, or a shard whose every accessor gives what its checks promise.
fn open_shard(bytes: &[u8], mounting: usize, claim: &Claim) -> Result<(), TestCaseError> {
    let path = scratch().join("traj-000000.safetensors");
    put(&path, bytes);
    let m = Mounting::ALL[claim.sensors.unwrap_or(mounting)];
    let sensors = [m.left, m.right];
    let frames = (FRAMES as i64 + claim.frames) as usize;
    let size = if claim.original_size {
        valid_shards()[mounting].len()
    } else {
        bytes.len()
    } as u64;
    let s = match Shard::open(&path, frames, sensors, size) {
        Err(e) => return check_error(&e, &path),
        Ok(s) => s,
    };
    let n = s.frames();
    prop_assert_eq!(n, frames);
    prop_assert_eq!(s.time().len(), n);
    prop_assert_eq!(s.contact().len(), n);
    for (name, per_frame) in [
        ("time", 1),
        ("opening", 1),
        ("grasp_force", 1),
        ("normal_force", 2),
        ("indentor_pose", 7),
        ("pad_poses", 14),
    ] {
        prop_assert_eq!(s.f64s(name).len(), n * per_frame, "{}", name);
    }
    let _ = s.config_sha256();
    for (side, kind) in sensors.into_iter().enumerate() {
        for f in 0..n {
            let o = s.observation(side, f);
            prop_assert_eq!(o.kind(), kind);
            match &o {
                Observation::Daimon(d) => {
                    prop_assert_eq!(d.image.len(), DAIMON_SIZE * DAIMON_SIZE * 3)
                }
                Observation::EFlesh(e) => prop_assert_eq!(e.field_ut.len(), EFLESH_CHANNELS),
                Observation::FlexiTac(t) => {
                    prop_assert_eq!(t.raw.len(), FLEXITAC_ROWS * FLEXITAC_COLS);
                    prop_assert_eq!(t.pressure.len(), FLEXITAC_ROWS * FLEXITAC_COLS);
                }
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn manifest_over_arbitrary_bytes(
        bytes in prop_oneof![
            vec(any::<u8>(), 0..4096),
            "[\\[\\]{}\",:0-9a-z_ .-]{0,400}".prop_map(String::into_bytes),
        ],
    ) {
        open_manifest(&bytes)?;
    }

    #[test]
    fn manifest_over_damaged_valid_manifests(edits in vec(manifest_edit(), 1..5)) {
        open_manifest(&edited_manifest(&edits))?;
    }

    #[test]
    fn shard_over_damaged_valid_shards(
        mounting in 0..Mounting::ALL.len(),
        edits in vec(shard_edit(), 1..4),
        claim in claim(),
    ) {
        let mut bytes = valid_shards()[mounting].clone();
        for e in &edits {
            apply_shard(&mut bytes, e);
        }
        open_shard(&bytes, mounting, &claim)?;
    }
}

#[test]
fn the_valid_files_read_back() {
    open_manifest(valid_manifest()).unwrap();
    let claim = Claim {
        frames: 0,
        sensors: None,
        original_size: false,
    };
    for (k, bytes) in valid_shards().iter().enumerate() {
        open_shard(bytes, k, &claim).unwrap();
    }
}

/// Found by `shard_over_damaged_valid_shards` (bit 0 of a header byte flipped, renaming
/// `grasp_force` to `frasp_force`): a shard without `opening` or `grasp_force` passed the reader's checks, and
/// `f64s` on it panicked.
#[test]
fn a_shard_without_a_tensor_its_accessors_read_is_refused() {
    let m = Mounting::ALL[4];
    for name in ["opening", "grasp_force"] {
        let mut bytes = valid_shards()[4].clone();
        let n = header_len(&bytes).unwrap();
        let key = format!("\"{name}\"");
        let at = bytes[8..8 + n]
            .windows(key.len())
            .position(|w| w == key.as_bytes())
            .unwrap();
        // The key's last letter, one bit off.
        bytes[8 + at + key.len() - 2] ^= 1;
        let path = scratch().join("traj-000000.safetensors");
        put(&path, &bytes);
        let err = Shard::open(&path, FRAMES, [m.left, m.right], bytes.len() as u64).unwrap_err();
        check_error(&err, &path).unwrap();
        assert!(
            err.to_string()
                .contains(&format!("tensor `{name}` is missing")),
            "{err}"
        );
    }
}

/// Found by `manifest_over_damaged_valid_manifests`: with a magnetometer position duplicated,
/// a manifest of six positions for the five chips opened, and the rotation it gave indexed
/// past the eFlesh field (a panic); four (the centre deleted) opened too, and so did five
/// with one twice (the centre deleted, a corner duplicated: a 10^6-case run), with a
/// rotation that was not a half turn.
#[test]
fn a_magnetometer_layout_of_another_size_or_with_a_shared_position_is_refused() {
    for (delete, duplicate) in [(None, Some(1)), (Some(0), None), (Some(0), Some(1))] {
        let mut v: Value = serde_json::from_slice(valid_manifest()).unwrap();
        let mags = v["eflesh_magnetometers"].as_array_mut().unwrap();
        if let Some(k) = delete {
            mags.remove(k);
        }
        if let Some(k) = duplicate {
            mags.insert(k, mags[k].clone());
        }
        let dir = scratch();
        let path = dir.join("manifest.json");
        put(&path, &serde_json::to_vec(&v).unwrap());
        let err = Dataset::open(&dir).unwrap_err();
        check_error(&err, &path).unwrap();
        assert!(err.to_string().contains("eflesh_magnetometers"), "{err}");
    }
}
