//! `tactx export-torch` end to end at tiny scale: a tiny dataset, a two-epoch run, its
//! latents from `tactx encode`, and its export, which `tests/export_torch_check.py`
//! re-encodes from the dataset's raw values in numpy (and, with PyTorch, through
//! `python/tactx_torch.py`) to tactx's latents. Bad input is one line.

use crate::common::{err_line, ok, pair_dataset};

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// tests/it/train.rs's network: every block kind (identity and projection shortcuts), the
/// Daimon projection to the feature, a two-layer eFlesh MLP.
const TRAIN: &str = r#"
[train]
epochs = 2
batch_size = 16
learning_rate = 1e-3
checkpoint_every = 2
keep_checkpoints = 1

[train.model]
feature_dim = 64
daimon_resolution = 28
daimon_stem = 8
daimon_widths = [8, 16]
daimon_blocks = [1, 1]
daimon_decoder = [16, 8]
eflesh_hidden = [16, 32]
flexitac_widths = [8, 16]
"#;

fn tactx(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tactx"))
        .args(args)
        .output()
        .unwrap()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The folders of the pipeline: the shared dataset, and this test's run, latents, export.
struct Fixture {
    root: PathBuf,
    data: PathBuf,
    run: PathBuf,
    latents: PathBuf,
    export: PathBuf,
}

/// Trains, encodes and exports under `root` (a test's own temporary folder) on the shared
/// dataset.
fn pipeline(root: &Path) -> Fixture {
    let f = Fixture {
        data: pair_dataset().to_path_buf(),
        run: root.join("run"),
        latents: root.join("latents.safetensors"),
        export: root.join("export"),
        root: root.to_path_buf(),
    };
    let train_cfg = f.root.join("train.toml");
    std::fs::write(
        &train_cfg,
        format!("seed = 42\n[grasp]\nepisodes_per_indentor = 1\n{TRAIN}"),
    )
    .unwrap();
    ok(&tactx(&[
        "train",
        "--config",
        s(&train_cfg),
        "--dataset",
        s(&f.data),
        "--out",
        s(&f.run),
    ]));
    ok(&tactx(&[
        "encode",
        "--checkpoint",
        s(&f.run),
        "--dataset",
        s(&f.data),
        "--out",
        s(&f.latents),
    ]));
    let out = ok(&tactx(&["export-torch", s(&f.run), "--out", s(&f.export)]));
    assert!(out.contains("exported 3 encoders"), "{out}");
    f
}

/// Runs the checker with `python` on `export` and `f`'s run, dataset and latents.
fn check(python: &str, f: &Fixture, export: &Path, extra: &[&str]) -> Output {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/export_torch_check.py");
    Command::new(python)
        .arg(script)
        .args([s(export), s(&f.run), s(&f.data), s(&f.latents)])
        .args(extra)
        .output()
        .unwrap_or_else(|e| panic!("{python}: cannot run: {e}"))
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn numpy_reproduces_tactx_encode_from_the_export_and_bad_input_is_one_line() {
    let tmp = tempfile::tempdir().unwrap();
    let f = pipeline(tmp.path());
    for name in [
        "manifest.json",
        "daimon.json",
        "eflesh.safetensors",
        "flexitac.json",
    ] {
        assert!(f.export.join(name).is_file(), "{name} missing");
    }
    let o = check("python3", &f, &f.export, &[]);
    assert!(o.status.success(), "{}", text(&o));
    let out = text(&o);
    for sensor in ["daimon", "eflesh", "flexitac"] {
        assert!(out.contains(&format!("{sensor}: ")), "{out}");
    }
    assert!(out.contains("ok numpy"), "{out}");

    // The checker fails when the normalization is not the one tactx applied.
    let bad = f.root.join("export-bad-norm");
    std::fs::create_dir_all(&bad).unwrap();
    for e in std::fs::read_dir(&f.export).unwrap() {
        let p = e.unwrap().path();
        std::fs::copy(&p, bad.join(p.file_name().unwrap())).unwrap();
    }
    let cfg_path = bad.join("eflesh.json");
    let mut cfg: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&cfg_path).unwrap()).unwrap();
    let std0 = cfg["input"]["std"][0].as_f64().unwrap();
    cfg["input"]["std"][0] = serde_json::json!(std0 * 1.5);
    std::fs::write(&cfg_path, cfg.to_string()).unwrap();
    let o = check("python3", &f, &bad, &[]);
    assert!(!o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("eflesh: mu differs"), "{}", text(&o));

    // A second export of the same run gives the same files.
    let again = f.root.join("export-again");
    ok(&tactx(&["export-torch", s(&f.run), "--out", s(&again)]));
    for name in ["daimon.safetensors", "eflesh.json", "manifest.json"] {
        assert_eq!(
            std::fs::read(f.export.join(name)).unwrap(),
            std::fs::read(again.join(name)).unwrap(),
            "{name}"
        );
    }

    // Bad input: one line each.
    let out = f.root.join("unused");
    // Not a run folder: the dataset, and a folder that does not exist.
    let e = err_line(&tactx(&["export-torch", s(&f.data), "--out", s(&out)]));
    assert!(
        e.contains("not a run folder") && e.contains(s(&f.data)),
        "{e}"
    );
    let none = f.root.join("no-such-run");
    let e = err_line(&tactx(&["export-torch", s(&none), "--out", s(&out)]));
    assert!(e.contains("not a run folder"), "{e}");
    // A run without its encoders (an unfinished one).
    let half = f.root.join("half-run");
    std::fs::create_dir_all(&half).unwrap();
    std::fs::copy(f.run.join("run.json"), half.join("run.json")).unwrap();
    let e = err_line(&tactx(&["export-torch", s(&half), "--out", s(&out)]));
    assert!(e.contains("daimon.safetensors: missing"), "{e}");
    // An output that cannot be a folder.
    let file = f.root.join("a-file");
    std::fs::write(&file, "x").unwrap();
    let e = err_line(&tactx(&["export-torch", s(&f.run), "--out", s(&file)]));
    assert!(e.contains("is not a folder"), "{e}");
    let under = file.join("sub");
    let e = err_line(&tactx(&["export-torch", s(&f.run), "--out", s(&under)]));
    assert!(e.contains("cannot create"), "{e}");
}

/// With PyTorch: the export loads strictly into python/tactx_torch.py and gives tactx's
/// latents. `TACTX_TORCH=1 cargo test --test it export_torch -- --ignored` runs it (python3, or
/// `TACTX_TORCH_PYTHON`, must have torch and safetensors; a missing torch then fails).
#[test]
#[ignore = "needs PyTorch: TACTX_TORCH=1 [TACTX_TORCH_PYTHON=...] cargo test --test it export_torch -- --ignored"]
fn pytorch_module_reproduces_tactx_encode() {
    // Run without torch (e.g. `--include-ignored`), the check fails rather than passing
    // unchecked.
    assert_eq!(
        std::env::var("TACTX_TORCH").as_deref(),
        Ok("1"),
        "the PyTorch check needs torch: set TACTX_TORCH=1 (and TACTX_TORCH_PYTHON) to run it"
    );
    let python = std::env::var("TACTX_TORCH_PYTHON").unwrap_or_else(|_| "python3".into());
    let probe = Command::new(&python)
        .args([
            "-c",
            "import torch, safetensors.torch; print(torch.__version__)",
        ])
        .output()
        .unwrap_or_else(|e| panic!("{python}: cannot run: {e}"));
    assert!(
        probe.status.success(),
        "TACTX_TORCH=1 but {python} cannot import torch and safetensors.torch: {}",
        text(&probe)
    );
    let tmp = tempfile::tempdir().unwrap();
    let f = pipeline(tmp.path());
    let module = Path::new(env!("CARGO_MANIFEST_DIR")).join("python");
    let o = check(&python, &f, &f.export, &["--torch", s(&module)]);
    assert!(o.status.success(), "{}", text(&o));
    assert!(text(&o).contains("ok torch"), "{}", text(&o));
    eprintln!("{}", text(&o));
}
