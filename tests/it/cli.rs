//! The `tactx` command line end to end: probe output, figures, and one clear line for every
//! kind of bad input (never a panic).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn tactx(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tactx"))
        .args(args)
        .output()
        .expect("the tactx binary runs")
}

fn repo_assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
}

/// A copy of the shipped assets in a temporary folder, for a test to break.
fn assets_copy() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    let src = repo_assets();
    std::fs::create_dir(dir.path().join("sensors")).unwrap();
    for f in [
        "franka_hand.urdf",
        "indentors.toml",
        "sensors/daimon.toml",
        "sensors/eflesh.toml",
        "sensors/flexitac.toml",
    ] {
        std::fs::copy(src.join(f), dir.path().join(f)).unwrap();
    }
    dir
}

fn edit(path: &Path, from: &str, to: &str) {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.contains(from), "{} has no `{from}`", path.display());
    std::fs::write(path, text.replacen(from, to, 1)).unwrap();
}

/// A failure: non-zero exit, one error line on stderr containing every `needle`, no panic.
fn assert_clear_error(out: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !out.status.success(),
        "expected failure, got success; stderr: {err}"
    );
    assert!(!err.contains("panicked"), "panicked: {err}");
    let first = err
        .lines()
        .find(|l| l.starts_with("error"))
        .unwrap_or_else(|| panic!("no error line in: {err}"));
    for n in needles {
        assert!(
            first.contains(n),
            "error line `{first}` does not mention `{n}`"
        );
    }
}

fn probe(assets: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["probe", "--assets", assets.to_str().unwrap()];
    args.extend_from_slice(extra);
    tactx(&args)
}

#[test]
fn probe_json_reports_force_indentation_and_signal() {
    let out = probe(
        &repo_assets(),
        &[
            "--sensor",
            "flexitac",
            "--indentor",
            "square",
            "--force",
            "2.5",
            "--json",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["sensor"], "flexitac");
    assert!((v["normal_force_n"].as_f64().unwrap() - 2.5).abs() < 1e-12);
    assert!(v["indentation_mm"].as_f64().unwrap() > 0.0);
    assert!(v["signal"]["taxel_sum"].as_f64().unwrap() > 0.0);
}

#[test]
fn probe_by_depth_finds_the_force_that_gives_it() {
    let out = probe(
        &repo_assets(),
        &[
            "--sensor",
            "daimon",
            "--indentor",
            "small_ball",
            "--depth",
            "0.0005",
            "--json",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(
        (v["indentation_mm"].as_f64().unwrap() - 0.5).abs() < 1e-3,
        "{v}"
    );
    assert!(v["normal_force_n"].as_f64().unwrap() > 0.0);
}

#[test]
fn probe_saves_a_png_of_each_sensor() {
    let dir = tempfile::tempdir().unwrap();
    // At least the panels at their own resolution: Daimon's three 224 px fields side by
    // side over the 240 x 320 composite; eFlesh's 320 px view beside its 5 x 3 table;
    // FlexiTac's two 16 x 12 grids at 24 px a taxel; plus titles and colour bars.
    for (sensor, w, h) in [
        ("daimon", 3 * 224, 224 + 240),
        ("eflesh", 320 + 3 * 40, 320),
        ("flexitac", 2 * 384, 288),
    ] {
        let png = dir.path().join(format!("{sensor}.png"));
        let out = probe(
            &repo_assets(),
            &[
                "--sensor",
                sensor,
                "--indentor",
                "triangle",
                "--force",
                "3",
                "--save",
                png.to_str().unwrap(),
            ],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let img = image::open(&png).unwrap().to_rgb8();
        assert!(
            img.width() > w && img.height() > h,
            "{sensor}: {} x {}",
            img.width(),
            img.height()
        );
        // Titles and colour-bar labels are drawn: dark text pixels on the white background
        // above the first panel.
        let dark = (0..img.width())
            .flat_map(|x| (0..40).map(move |y| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0.iter().all(|&c| c < 80))
            .count();
        assert!(dark > 50, "{sensor}: no title drawn");
    }
}

#[test]
fn unknown_indentor_lists_the_known_ones() {
    let out = probe(
        &repo_assets(),
        &["--sensor", "daimon", "--indentor", "banana", "--force", "1"],
    );
    assert_clear_error(&out, &["banana", "small_ball", "indentors.toml"]);
}

#[test]
fn unknown_sensor_says_what_is_expected() {
    let out = probe(
        &repo_assets(),
        &[
            "--sensor",
            "gelsight",
            "--indentor",
            "small_ball",
            "--force",
            "1",
        ],
    );
    assert_clear_error(&out, &["gelsight", "daimon, eflesh or flexitac"]);
}

#[test]
fn out_of_range_load_is_refused() {
    let out = probe(
        &repo_assets(),
        &[
            "--sensor",
            "daimon",
            "--indentor",
            "small_ball",
            "--force",
            "-2",
        ],
    );
    assert_clear_error(&out, &["--force", "-2"]);
    let out = probe(
        &repo_assets(),
        &[
            "--sensor",
            "daimon",
            "--indentor",
            "small_ball",
            "--depth",
            "1",
        ],
    );
    assert_clear_error(&out, &["--depth"]);
}

#[test]
fn sensor_parameter_out_of_physical_range_names_file_and_field() {
    let a = assets_copy();
    edit(
        &a.path().join("sensors/daimon.toml"),
        "youngs_modulus = 1.2e6",
        "youngs_modulus = -3.0",
    );
    let out = probe(
        a.path(),
        &[
            "--sensor",
            "daimon",
            "--indentor",
            "small_ball",
            "--force",
            "1",
        ],
    );
    assert_clear_error(&out, &["daimon.toml", "youngs_modulus", "Pa", "-3"]);
}

#[test]
fn malformed_sensor_toml_names_file_and_place() {
    let a = assets_copy();
    edit(
        &a.path().join("sensors/eflesh.toml"),
        "cells = 52",
        "cells = ",
    );
    let out = probe(
        a.path(),
        &[
            "--sensor",
            "eflesh",
            "--indentor",
            "small_ball",
            "--force",
            "1",
        ],
    );
    assert_clear_error(&out, &["eflesh.toml"]);
}

#[test]
fn misspelled_sensor_field_is_named() {
    let a = assets_copy();
    edit(
        &a.path().join("sensors/flexitac.toml"),
        "pitch = 0.002",
        "pich = 0.002",
    );
    let out = probe(
        a.path(),
        &[
            "--sensor",
            "flexitac",
            "--indentor",
            "small_ball",
            "--force",
            "1",
        ],
    );
    assert_clear_error(&out, &["flexitac.toml", "pich"]);
}

#[test]
fn malformed_indentor_catalogue_names_file_and_field() {
    let a = assets_copy();
    edit(
        &a.path().join("indentors.toml"),
        "radius = 0.004 }",
        "radius = -0.004 }",
    );
    let out = probe(
        a.path(),
        &[
            "--sensor",
            "daimon",
            "--indentor",
            "small_ball",
            "--force",
            "1",
        ],
    );
    assert_clear_error(&out, &["indentors.toml", "radius"]);
}

#[test]
fn malformed_urdf_names_the_file() {
    let a = assets_copy();
    edit(&a.path().join("franka_hand.urdf"), "</robot>", "");
    let cfg = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/ci.toml");
    let out = tactx(&[
        "grasp",
        "--config",
        cfg.to_str().unwrap(),
        "--assets",
        a.path().to_str().unwrap(),
    ]);
    assert_clear_error(&out, &["franka_hand.urdf"]);
}

#[test]
fn malformed_experiment_names_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("bad.toml");
    std::fs::write(
        &cfg,
        "seed = 1\n[protocol]\nforce_range = [5.0, 1.0]\n[grasp]\nepisodes_per_indentor = 1\n",
    )
    .unwrap();
    let out = tactx(&[
        "grasp",
        "--config",
        cfg.to_str().unwrap(),
        "--assets",
        repo_assets().to_str().unwrap(),
    ]);
    assert_clear_error(&out, &["bad.toml", "force_range"]);
    std::fs::write(&cfg, "seed = 1\n[grasp]\nepisodes = 1\n").unwrap();
    let out = tactx(&["grasp", "--config", cfg.to_str().unwrap()]);
    assert_clear_error(&out, &["bad.toml", "episodes"]);
    let out = tactx(&[
        "grasp",
        "--config",
        dir.path().join("missing.toml").to_str().unwrap(),
    ]);
    assert_clear_error(&out, &["missing.toml"]);
}

#[test]
fn help_states_defaults() {
    let out = tactx(&["probe", "--help"]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    for needle in [
        "--sensor",
        "--indentor",
        "--depth",
        "--force",
        "--json",
        "--save",
        "default: 0",
    ] {
        assert!(
            text.contains(needle),
            "probe --help lacks `{needle}`:\n{text}"
        );
    }
    let out = tactx(&["grasp", "--help"]);
    assert!(String::from_utf8_lossy(&out.stdout).contains("default: experiments/ci.toml"));
}

#[cfg(feature = "rerun")]
#[test]
fn probe_writes_a_rerun_recording_without_a_viewer() {
    let dir = tempfile::tempdir().unwrap();
    for sensor in ["daimon", "eflesh", "flexitac"] {
        let rrd = dir.path().join(format!("{sensor}.rrd"));
        let out = probe(
            &repo_assets(),
            &[
                "--sensor",
                sensor,
                "--indentor",
                "circle",
                "--force",
                "2",
                "--rrd",
                rrd.to_str().unwrap(),
            ],
        );
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let bytes = std::fs::read(&rrd).unwrap();
        // An .rrd stream starts with rerun's magic; the Daimon images make it large.
        assert_eq!(&bytes[..3], b"RRF", "{sensor}: not an rrd stream");
        assert!(
            bytes.len() > if sensor == "daimon" { 200_000 } else { 200 },
            "{sensor}: {} bytes",
            bytes.len()
        );
        assert!(!dir.path().join(format!("{sensor}.rrd.partial")).exists());
    }
}

#[test]
fn generate_refuses_a_preset_without_a_usable_dataset_section() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("nodata.toml");
    let out = dir.path().join("out");
    let refused = |preset: &str, words: &[&str]| {
        std::fs::write(
            &cfg,
            format!("seed = 1\n[grasp]\nepisodes_per_indentor = 1\n{preset}"),
        )
        .unwrap();
        let o = tactx(&[
            "generate",
            "--config",
            cfg.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert_clear_error(&o, words);
    };
    refused("", &["nodata.toml", "[dataset]"]);
    refused(
        "[dataset]\ntrajectories_per_config = 2\nval_fraction = 1.5\n",
        &["nodata.toml", "val_fraction"],
    );
    refused(
        "[dataset]\ntrajectories_per_config = 2\nindentors = [\"banana\"]\n",
        &["banana"],
    );
    // Nothing that looks like a finished dataset was left behind.
    assert!(!out.join("manifest.json").exists());
}
