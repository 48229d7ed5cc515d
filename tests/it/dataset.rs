//! `tactx generate` end to end at tiny scale: deterministic whatever the thread count,
//! resumable, readable (memory-mapped here, and from Python with safetensors + json), and
//! every damaged file gets one clear line.

use crate::common::{err_line, ok};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use tactx::dataset::manifest::Dataset;
use tactx::dataset::pairing::contact_gate;

const TINY: &str = "seed = 7\n[protocol]\nframe_rate = 30.0\n[grasp]\nepisodes_per_indentor = 1\n[dataset]\ntrajectories_per_config = 2\nval_fraction = 0.5\nindentors = [\"small_ball\", \"square\"]\n";

fn generate(dir: &Path, out: &Path, threads: usize) -> Output {
    generate_preset(dir, out, threads, TINY)
}

fn generate_preset(dir: &Path, out: &Path, threads: usize, preset: &str) -> Output {
    let cfg = dir.join("tiny.toml");
    std::fs::write(&cfg, preset).unwrap();
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    Command::new(env!("CARGO_BIN_EXE_tactx"))
        .args([
            "generate",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--threads",
            &threads.to_string(),
        ])
        .args(["--assets", assets.to_str().unwrap()])
        .output()
        .unwrap()
}

fn files(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = vec![(
        PathBuf::from("manifest.json"),
        std::fs::read(dir.join("manifest.json")).unwrap(),
    )];
    let mut shards: Vec<_> = std::fs::read_dir(dir.join("shards"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    shards.sort();
    for p in shards {
        out.push((p.file_name().unwrap().into(), std::fs::read(&p).unwrap()));
    }
    out
}

#[test]
fn same_preset_same_bytes_whatever_the_threads_and_resume_after_interruption() {
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    ok(&generate(tmp.path(), &a, 1));
    ok(&generate(tmp.path(), &b, 2));
    let (fa, fb) = (files(&a), files(&b));
    assert_eq!(
        fa.len(),
        1 + 12,
        "manifest plus 6 configurations x 2 trajectories"
    );
    for ((na, ba), (nb, bb)) in fa.iter().zip(&fb) {
        assert_eq!(na, nb);
        assert!(ba == bb, "{} differs between 1 and 2 threads", na.display());
    }
    // An interrupted run: one shard gone, one half-written temporary, no manifest.
    std::fs::remove_file(b.join("shards/traj-000003.safetensors")).unwrap();
    std::fs::write(b.join("shards/traj-000004.partial"), b"half").unwrap();
    std::fs::remove_file(b.join("manifest.json")).unwrap();
    ok(&generate(tmp.path(), &b, 2));
    for ((na, ba), (_, bb)) in fa.iter().zip(&files(&b)) {
        assert!(ba == bb, "{} differs after resuming", na.display());
    }
}

#[test]
fn the_dataset_reads_back_with_pairs_labels_and_splits() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("ds");
    ok(&generate(tmp.path(), &out, 2));
    let ds = Dataset::open(&out).unwrap();
    let m = &ds.manifest;
    assert_eq!(m.trajectories.len(), 12);
    let mut mountings: Vec<&str> = m.trajectories.iter().map(|t| t.mounting.as_str()).collect();
    mountings.dedup();
    assert_eq!(mountings, ["DE", "ED", "EF", "FE", "FD", "DF"]);
    assert!(
        m.trajectories
            .iter()
            .any(|t| t.split == tactx::dataset::Split::Val)
    );
    assert!(
        m.trajectories
            .iter()
            .any(|t| t.split == tactx::dataset::Split::Train)
    );
    let mut contact_frames = 0;
    for (k, t) in m.trajectories.iter().enumerate() {
        let shard = ds.shard(k).unwrap();
        assert_eq!(
            shard.contact().iter().map(|&c| c as u8).collect::<Vec<_>>(),
            t.contact
        );
        // Approach starts out of contact; the stable grasp is in contact.
        assert_eq!(t.contact[0], 0, "trajectory {k} starts in contact");
        assert_eq!(
            t.contact[25], 1,
            "trajectory {k} is not in contact mid-grasp"
        );
        contact_frames += t.contact.iter().filter(|&&c| c == 1).count();
        // The label follows from the stored observations (Daimon decoded from int8).
        for f in [0, 12, 25, 40, 53] {
            let (l, r) = (shard.observation(0, f), shard.observation(1, f));
            assert_eq!(l.kind(), t.left);
            assert_eq!(
                contact_gate([&l, &r]),
                t.contact[f] == 1,
                "trajectory {k} frame {f}"
            );
            // The load-time rotation keeps what each sensor measures, and undoes itself.
            let [al, ar] = ds.aligned_pair(&shard, f);
            assert_eq!(al, l);
            assert_eq!(ds.rotation().apply(&ar), r);
            assert_eq!(contact_gate([&al, &ar]), t.contact[f] == 1);
        }
    }
    assert!(contact_frames > 12 * 20, "{contact_frames} contact frames");
}

#[test]
fn damaged_files_get_one_clear_line() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("ds");
    ok(&generate(tmp.path(), &out, 2));
    let shard = out.join("shards/traj-000000.safetensors");
    let bytes = std::fs::read(&shard).unwrap();
    std::fs::write(&shard, &bytes[..bytes.len() / 2]).unwrap();
    let shard_error = || {
        Dataset::open(&out)
            .unwrap()
            .shard(0)
            .unwrap_err()
            .to_string()
    };
    let e = shard_error();
    assert!(
        e.contains("traj-000000.safetensors") && e.contains("truncated"),
        "{e}"
    );
    // Same length, garbage header.
    let mut junk = bytes.clone();
    junk[8..40].copy_from_slice(&[b'#'; 32]);
    std::fs::write(&shard, &junk).unwrap();
    let e = shard_error();
    assert!(
        e.contains("traj-000000.safetensors") && e.contains("safetensors"),
        "{e}"
    );
    // A manifest with a wrong field.
    let mpath = out.join("manifest.json");
    let text = std::fs::read_to_string(&mpath).unwrap();
    std::fs::write(&mpath, text.replacen("\"split\":\"", "\"split\":\"x", 1)).unwrap();
    let e = Dataset::open(&out).unwrap_err().to_string();
    assert!(e.contains("manifest.json") && e.contains("split"), "{e}");
    // An output path that is a file, not a folder.
    let file = tmp.path().join("a_file");
    std::fs::write(&file, b"x").unwrap();
    let line = err_line(&generate(tmp.path(), &file.join("sub"), 1));
    assert!(line.contains("a_file"), "{line}");
}

#[test]
fn python_reads_it_with_safetensors_and_json_alone() {
    let probe = Command::new("python3")
        .args(["-c", "import safetensors.numpy, numpy"])
        .output();
    assert!(
        matches!(probe, Ok(ref o) if o.status.success()),
        "this test needs python3 with safetensors and numpy: \
         python3 -m pip install \"safetensors==0.8.0\" \"numpy>=1.26,<3\" (.ci/run does)"
    );
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("ds");
    ok(&generate(tmp.path(), &out, 2));
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/read_dataset.py");
    let run = Command::new("python3")
        .arg(&script)
        .arg(&out)
        .output()
        .unwrap();
    assert!(
        run.status.success(),
        "{}{}",
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr)
    );
    let text = String::from_utf8_lossy(&run.stdout);
    assert!(
        text.contains("frames 648") && text.contains("daimon (54, 224, 224, 3)"),
        "{text}"
    );
}

#[cfg(feature = "rerun")]
#[test]
fn view_saves_a_recording_of_one_trajectory_without_a_viewer() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("ds");
    ok(&generate(tmp.path(), &out, 2));
    let view = |episode: &str, rrd: &Path| {
        Command::new(env!("CARGO_BIN_EXE_tactx"))
            .args([
                "view",
                out.to_str().unwrap(),
                "--episode",
                episode,
                "--save",
                rrd.to_str().unwrap(),
            ])
            .output()
            .unwrap()
    };
    // Trajectory 0 is D-E: Daimon images make the recording large.
    let rrd = tmp.path().join("t0.rrd");
    ok(&view("0", &rrd));
    let bytes = std::fs::read(&rrd).unwrap();
    assert_eq!(&bytes[..3], b"RRF");
    assert!(
        bytes.len() > 54 * 100_000,
        "{} bytes for 54 Daimon frames",
        bytes.len()
    );
    let line = err_line(&view("99", &tmp.path().join("t99.rrd")));
    assert!(
        line.contains("99") && line.contains("ids 0 to 11"),
        "{line}"
    );
    assert!(!tmp.path().join("t99.rrd").exists());
}

#[test]
fn a_resumed_run_never_adopts_a_shard_of_another_preset() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("ds");
    ok(&generate(tmp.path(), &out, 2));
    let first = std::fs::read(out.join("shards/traj-000000.safetensors")).unwrap();
    // Interrupted before its manifest, then rerun with another seed into the same folder.
    std::fs::remove_file(out.join("manifest.json")).unwrap();
    ok(&generate_preset(
        tmp.path(),
        &out,
        2,
        &TINY.replace("seed = 7", "seed = 8"),
    ));
    let second = std::fs::read(out.join("shards/traj-000000.safetensors")).unwrap();
    assert!(first != second, "the shard of seed 7 was kept for seed 8");
    // With its manifest in place, a folder of other settings is refused outright.
    let line = err_line(&generate(tmp.path(), &out, 2));
    assert!(line.contains("other settings"), "{line}");
}

/// A disk that fills mid-write gives one line naming the file and leaves nothing that looks
/// complete. The full disk is a file-size limit (`ulimit -f`, with SIGXFSZ ignored so that
/// the write fails with EFBIG, as a full disk fails with ENOSPC): the first Daimon shard (8
/// MB) cannot be written under 1 MB.
#[cfg(unix)]
#[test]
fn a_full_disk_mid_write_gives_one_line_and_leaves_nothing_that_looks_complete() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("tiny.toml");
    std::fs::write(&cfg, TINY).unwrap();
    let out = tmp.path().join("full");
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let run = Command::new("bash")
        .arg("-c")
        .arg("ulimit -f 1024; trap '' XFSZ; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_tactx"))
        .args(["generate", "--config", cfg.to_str().unwrap()])
        .args(["--out", out.to_str().unwrap(), "--threads", "1"])
        .args(["--assets", assets.to_str().unwrap()])
        .output()
        .unwrap();
    let line = err_line(&run);
    assert!(
        line.contains("traj-") && line.contains("cannot write"),
        "{line}"
    );
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(
        stderr.lines().filter(|l| l.starts_with("error")).count(),
        1,
        "{stderr}"
    );
    assert!(!out.join("manifest.json").exists());
    // Whatever sits under a final name is whole; no temporary file is left.
    for e in std::fs::read_dir(out.join("shards")).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        assert!(!name.ends_with(".partial"), "left behind: {name}");
        let bytes = std::fs::read(&p).unwrap();
        assert!(
            safetensors::SafeTensors::deserialize(&bytes).is_ok(),
            "{name} looks complete but does not parse"
        );
    }
    // With room again, the same command finishes the dataset.
    ok(&generate(tmp.path(), &out, 1));
    assert!(Dataset::open(&out).is_ok());
}
