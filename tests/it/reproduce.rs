//! `tactx reproduce` and `tactx evaluate` end to end at tiny scale: the report's structure,
//! its numbers finite and in range, figures that decode, a rerun that skips every finished
//! stage, an interrupted stage that restarts to the same numbers, and clear refusals.

use crate::common::{err_line, ok};

use std::path::Path;
use std::process::Command;

use serde_json::Value;

/// Two seeds so every number gets a mean and a spread; two epochs of a tiny network.
const PRESET: &str = r#"
seed = 11
[protocol]
frame_rate = 30.0
[grasp]
episodes_per_indentor = 1
[dataset]
trajectories_per_config = 4
val_fraction = 0.4
indentors = ["small_ball", "square", "cylinder"]

[train]
epochs = 2
batch_size = 16
learning_rate = 1e-3
checkpoint_every = 1

[train.loss]
beta_warmup_epochs = 1
alpha_warmup_epochs = 1
temperature = 0.1

[train.model]
feature_dim = 32
daimon_resolution = 28
daimon_stem = 4
daimon_widths = [4, 8]
daimon_blocks = [1, 1]
daimon_decoder = [8, 4]
eflesh_hidden = [16, 32]
flexitac_widths = [4, 8]

[evaluate]
recon_objects = ["small_ball", "square"]

[evaluate.tsne]
points = 200
epochs = 250

[reproduce]
seeds = [1, 2]
transitive_variants = ["tactx", "recon_only", "l2_align"]
"#;

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_tactx")
}

fn assets() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("assets")
        .display()
        .to_string()
}

fn reproduce(preset: &Path, out: &Path) -> std::process::Output {
    reproduce_with(preset, out, &[])
}

fn reproduce_with(preset: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(exe())
        .args(["reproduce", "--config", preset.to_str().unwrap()])
        .args(["--out", out.to_str().unwrap(), "--assets", &assets()])
        .args(extra)
        .output()
        .unwrap()
}

fn read(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Asserts `v` is null or a finite number in [lo, hi].
fn in_range(v: &Value, lo: f64, hi: f64, what: &str) {
    if v.is_null() {
        return;
    }
    let x = v.as_f64().unwrap_or_else(|| panic!("{what}: {v}"));
    assert!(x.is_finite() && (lo..=hi).contains(&x), "{what}: {x}");
}

fn stat(v: &Value, lo: f64, hi: f64, what: &str, seeds: u64) {
    in_range(&v["mean"], lo, hi, what);
    in_range(&v["std"], 0.0, hi - lo, what);
    assert!(v["n"].as_u64().unwrap() <= seeds, "{what}");
}

/// The stages a report's run did not find finished.
fn redone(report: &Value) -> Vec<&str> {
    report["stages"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|s| s["skipped"] == false)
        .map(|s| s["stage"].as_str().unwrap())
        .collect()
}

/// Every file under `dir`.
fn walk(dir: &Path) -> Vec<std::path::PathBuf> {
    let mut out = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            out.extend(walk(&p));
        } else {
            out.push(p);
        }
    }
    out
}

fn png(path: &Path) {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    let mut colours: Vec<_> = img.pixels().map(|p| p.0).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(colours.len() > 8, "{}: nearly blank", path.display());
}

#[test]
fn reproduce_writes_a_complete_report_and_resumes() {
    let tmp = tempfile::tempdir().unwrap();
    let preset = tmp.path().join("tiny.toml");
    std::fs::write(&preset, PRESET).unwrap();
    let out = tmp.path().join("study");
    let stdout = ok(&reproduce(&preset, &out));
    assert!(stdout.contains("report:"), "{stdout}");

    let r = read(&out.join("report.json"));
    assert_eq!(r["format"], "tactx-report/1");
    assert_eq!(r["seeds"], serde_json::json!([1, 2]));
    assert_eq!(r["preset_sha256"].as_str().unwrap().len(), 64);
    let variants = r["variants"].as_array().unwrap();
    let names: Vec<&str> = variants
        .iter()
        .map(|v| v["objective"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        ["tactx", "recon_only", "contrastive_only", "l2_align"]
    );
    for v in variants.iter().chain(std::iter::once(&r["untrained"])) {
        let s = if v.get("summary").is_some() {
            &v["summary"]
        } else {
            v
        };
        for p in ["D_DE", "D_EF", "D_FD"] {
            stat(&s["pair_cosine"][p], -1.0, 1.0, p, 2);
            assert_eq!(s["pair_cosine"][p]["n"], 2, "{p}: both seeds");
        }
        stat(&s["pair_cosine_mean"], -1.0, 1.0, "pair cosine", 2);
        stat(&s["sensor_probe"], 0.0, 1.0, "probe", 2);
        assert_eq!(s["sensor_probe"]["n"], 2);
        stat(&s["transitive"], -1.0, 1.0, "transitive", 2);
        stat(&s["object_self"], 0.0, 1.0, "object self", 2);
        stat(&s["object_cross"], 0.0, 1.0, "object cross", 2);
        stat(&s["recon_self"], 0.0, 100.0, "recon self", 2);
        stat(&s["recon_cross"], 0.0, 100.0, "recon cross", 2);
    }
    // Transitive models exist for three variants only; contrastive-only has no decoders.
    let by = |name: &str| variants.iter().find(|v| v["objective"] == name).unwrap();
    assert_eq!(by("tactx")["summary"]["transitive"]["n"], 2);
    assert_eq!(by("contrastive_only")["summary"]["transitive"]["n"], 0);
    assert_eq!(by("contrastive_only")["summary"]["recon_self"]["n"], 0);
    assert_eq!(by("tactx")["summary"]["recon_self"]["n"], 2);
    assert_eq!(by("tactx")["paper"]["sensor_probe"], 0.475);
    assert_eq!(by("recon_only")["paper"]["transitive"], 0.626);
    assert_eq!(by("tactx")["runs"].as_array().unwrap().len(), 4);

    let checks = r["checks"].as_array().unwrap();
    assert_eq!(checks.len(), 5);
    for c in checks {
        assert!(c["claim"].is_string() && c["paper"].is_string() && c["ours"].is_string());
        assert!(c["holds"].is_boolean(), "every variant ran: {c}");
    }

    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for needle in [
        "## 4.1 Sensor-identity probe",
        "## 4.2 Transitive",
        "## 4.3 Object classification",
        "| tactx |",
        "47.5%",
        "0.928",
        "60.8%",
        "±",
        "figures/tsne.png",
        "## Does the latent carry the contact?",
        "active units",
    ] {
        assert!(md.contains(needle), "report.md lacks {needle:?}:\n{md}");
    }
    for f in [
        "alignment",
        "cosine-distributions",
        "transitive",
        "sensor-probe",
        "objects",
        "tsne",
        "reconstruction-tactx",
        "reconstruction-l2_align",
    ] {
        png(&out.join("figures").join(format!("{f}.png")));
    }
    assert!(
        !out.join("figures/reconstruction-contrastive_only.png")
            .exists()
    );
    #[cfg(feature = "rerun")]
    assert!(std::fs::metadata(out.join("report.rrd")).unwrap().len() > 1000);

    // Every stage ran this time.
    let stages = r["stages"].as_array().unwrap();
    assert_eq!(stages.len(), 1 + 2 * 2 * 7 + 1);
    assert!(stages.iter().all(|s| s["skipped"] == false));

    // A rerun skips every finished stage and reports the same numbers.
    ok(&reproduce(&preset, &out));
    let again = read(&out.join("report.json"));
    let skipped: Vec<bool> = again["stages"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["skipped"].as_bool().unwrap())
        .collect();
    assert!(
        skipped[..skipped.len() - 1].iter().all(|s| *s),
        "{skipped:?}"
    );
    assert_eq!(again["variants"], r["variants"]);

    // Interrupted runs (final model not yet written) and a lost evaluation restart
    // cleanly, to the same numbers; each run is evaluated as soon as it is trained. Redone
    // two at a time on one thread each (`--jobs 2`), the numbers are still the same to the
    // bit as those of the runs trained one after the other on every core.
    let run = out.join("runs/seed-2/l2_align");
    for dir in [&run, &out.join("runs/seed-1/recon_only")] {
        std::fs::remove_file(dir.join("model.safetensors")).unwrap();
        std::fs::remove_dir_all(dir.join("encoders")).unwrap();
    }
    std::fs::remove_file(out.join("runs/seed-1/tactx/eval/evaluation.json")).unwrap();
    ok(&reproduce_with(
        &preset,
        &out,
        &["--jobs", "2", "--threads", "2"],
    ));
    let third = read(&out.join("report.json"));
    let mut redone_third = redone(&third);
    assert_eq!(redone_third.pop(), Some("report"));
    redone_third.sort();
    assert_eq!(
        redone_third,
        [
            "evaluate runs/seed-1/recon_only",
            "evaluate runs/seed-1/tactx",
            "evaluate runs/seed-2/l2_align",
            "train runs/seed-1/recon_only",
            "train runs/seed-2/l2_align",
        ]
    );
    assert_eq!(third["variants"], r["variants"]);

    // The results alone (scripts/keep-results: no weights, no dataset), carried into a new
    // folder beside the same dataset, are a finished study: nothing is trained again.
    let kept = tmp.path().join("kept");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/keep-results");
    ok(&Command::new("bash")
        .arg(&script)
        .args([&out, &kept])
        .output()
        .unwrap());
    assert!(!kept.join("dataset").exists());
    assert!(!kept.join("runs/seed-1/tactx/model.safetensors").exists());
    assert!(kept.join("runs/seed-1/tactx/eval/evaluation.json").exists());
    let copy = |from: &Path, to: &Path| {
        std::fs::create_dir_all(to.join("shards")).unwrap();
        for e in walk(from) {
            std::fs::copy(&e, to.join(e.strip_prefix(from).unwrap())).unwrap();
        }
    };
    copy(&out.join("dataset"), &kept.join("dataset"));
    let stdout = ok(&reproduce(&preset, &kept));
    assert!(stdout.contains("kept as results"), "{stdout}");
    let fourth = read(&kept.join("report.json"));
    assert_eq!(redone(&fourth), ["report"]);
    for (a, b) in fourth["variants"]
        .as_array()
        .unwrap()
        .iter()
        .zip(r["variants"].as_array().unwrap())
    {
        assert_eq!(a["summary"], b["summary"]);
        assert_eq!(a["seeds"], b["seeds"]);
    }

    // `tactx evaluate` on one run alone.
    let alone = tmp.path().join("alone");
    let stdout = ok(&Command::new(exe())
        .args(["evaluate", "--run", run.to_str().unwrap()])
        .args(["--config", preset.to_str().unwrap()])
        .args(["--out", alone.to_str().unwrap()])
        .output()
        .unwrap());
    assert!(
        stdout.contains("untrained") && stdout.contains("trained"),
        "{stdout}"
    );
    assert!(
        stdout.contains("posteriors on validation") && stdout.contains("active"),
        "{stdout}"
    );
    let e = read(&alone.join("evaluation.json"));
    for sensor in ["daimon", "eflesh", "flexitac"] {
        let d = &e["trained"]["latent"][sensor];
        assert!(d["kl"].as_f64().unwrap() >= 0.0, "{d}");
        assert!(d["active_units"].as_u64().unwrap() <= 16, "{d}");
        assert!(d["recon_mean_predictor"].as_f64().unwrap() > 0.0, "{d}");
        // The untrained model's decoders are not scored.
        assert!(e["untrained"]["latent"][sensor]["recon_self"].is_null());
    }
    assert_eq!(e["format"], "tactx-eval/1");
    assert_eq!(e["objective"], "l2_align");
    assert_eq!(e["seed"], 2);
    for f in ["cosines", "tsne", "reconstruction"] {
        png(&alone.join(format!("{f}.png")));
    }
    // Deterministic to the bit, t-SNE included.
    let study = read(&run.join("eval/evaluation.json"));
    assert_eq!(e["trained"], study["trained"]);
    assert_eq!(e["untrained"], study["untrained"]);

    // Refusals: a study folder of other settings, and a folder that is not a run.
    let other = tmp.path().join("other.toml");
    std::fs::write(&other, PRESET.replace("seed = 11", "seed = 12")).unwrap();
    let e = err_line(&reproduce(&other, &out));
    assert!(e.contains("other settings"), "{e}");
    let e = err_line(
        &Command::new(exe())
            .args(["evaluate", "--run", tmp.path().to_str().unwrap()])
            .output()
            .unwrap(),
    );
    assert!(e.contains("not a training run"), "{e}");
    for (bad, needle) in [
        ("[evaluate]\nbatchh = 3\n", "batchh"),
        ("[evaluate]\nbatch = 0\n", "batch"),
        ("[evaluate.tsne]\npoints = 2\n", "tsne"),
        ("[reproduce]\nvariants = [\"tactx\", \"bogus\"]\n", "bogus"),
        ("[reproduce]\nvariants = []\n", "reproduce.variants"),
    ] {
        // The preset up to its own [evaluate] section, then the bad section.
        let text = PRESET.split("[evaluate]\n").next().unwrap().to_string() + bad;
        let path = tmp.path().join("bad.toml");
        std::fs::write(&path, text).unwrap();
        let e = err_line(&reproduce(&path, &tmp.path().join("bad-out")));
        assert!(e.contains("bad.toml") && e.contains(needle), "{bad}: {e}");
    }
}

/// The scaling curves: every point trained with its own data or steps, evaluated, in the
/// report's JSON, Markdown and figures; a rerun resumes every point.
#[test]
fn scaling_curves_train_each_point_and_land_in_the_report() {
    let tmp = tempfile::tempdir().unwrap();
    let preset = tmp.path().join("scaling.toml");
    let text = PRESET
        .replace("seeds = [1, 2]", "seeds = [3]\nvariants = [\"tactx\"]")
        .replace(
            "transitive_variants = [\"tactx\", \"recon_only\", \"l2_align\"]",
            "transitive_variants = []\n[reproduce.scaling]\ntrajectories = [1, 2]\nsteps = [2, 6]",
        );
    std::fs::write(&preset, &text).unwrap();
    let out = tmp.path().join("out");
    ok(&reproduce(&preset, &out));
    let r = read(&out.join("report.json"));
    let s = &r["scaling"];
    assert_eq!(s["seed"], 3);
    assert_eq!(s["data"].as_array().unwrap().len(), 2);
    assert_eq!(s["compute"].as_array().unwrap().len(), 2);
    let steps: Vec<u64> = s["compute"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["steps"].as_u64().unwrap())
        .collect();
    // Two epochs: 2 and 6 steps are 1 and 3 steps an epoch.
    assert_eq!(steps, [2, 6]);
    // Every run took the steps its point states, over two epochs: 3 an epoch for steps-6,
    // and the preset's full-data pass for both points of the data curve alike.
    let mut data_steps = Vec::new();
    for curve in ["data", "compute"] {
        for p in s[curve].as_array().unwrap() {
            let name = p["run"].as_str().unwrap();
            in_range(&p["numbers"]["object_self"], 0.0, 1.0, name);
            in_range(&p["numbers"]["transitive"], -1.0, 1.0, name);
            let lines = std::fs::read_to_string(Path::new(name).join("metrics.jsonl")).unwrap();
            assert_eq!(lines.lines().count(), 2, "{name}");
            for line in lines.lines() {
                let m: Value = serde_json::from_str(line).unwrap();
                assert_eq!(
                    2 * m["steps"].as_u64().unwrap(),
                    p["steps"].as_u64().unwrap()
                );
            }
            if curve == "data" {
                data_steps.push(p["steps"].as_u64().unwrap());
            }
        }
    }
    assert!(data_steps.len() == 2 && data_steps[0] == data_steps[1] && data_steps[0] >= 2);
    // One training trajectory per pair dataset: the run's normalization saw fewer frames.
    let few = read(&out.join("runs/seed-3/scaling/trajectories-1/normalization.json"));
    let all = read(&out.join("runs/seed-3/scaling/steps-6/normalization.json"));
    assert!(few["frames"][0].as_u64().unwrap() < all["frames"][0].as_u64().unwrap());
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        md.contains("## Scaling") && md.contains("1 traj.") && md.contains("6 steps"),
        "{md}"
    );
    png(&out.join("figures/scaling-data.png"));
    png(&out.join("figures/scaling-compute.png"));
    let again = ok(&reproduce(&preset, &out));
    assert!(
        !again.contains("train runs/seed-3/scaling/steps-2\n"),
        "{again}"
    );
    // A scaling section asking for nothing is refused, naming it.
    std::fs::write(
        &preset,
        text.replace("trajectories = [1, 2]\nsteps = [2, 6]", "trajectories = []"),
    )
    .unwrap();
    let e = err_line(&reproduce(&preset, &tmp.path().join("other")));
    assert!(e.contains("reproduce.scaling"), "{e}");
}

/// `scripts/keep-results` keeps every finished run, the scaling curves' points (one level
/// deeper) included, and drops every unfinished one, at either depth; of the policy study it
/// keeps the tables, figures and runs' records, not the demonstrations, weights or
/// recordings.
#[test]
fn keep_results_keeps_finished_runs_at_any_depth_and_drops_the_rest() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("out");
    let runs = [
        ("runs/seed-1/tactx", true),
        ("runs/seed-1/recon_only", false),
        ("runs/seed-1/scaling/steps-100", true),
        ("runs/seed-1/scaling/steps-300", false),
    ];
    for (run, finished) in runs {
        let dir = out.join(run);
        std::fs::create_dir_all(dir.join("eval")).unwrap();
        for f in ["run.json", "metrics.jsonl", "normalization.json"] {
            std::fs::write(dir.join(f), "{}").unwrap();
        }
        std::fs::write(dir.join("model.safetensors"), "weights").unwrap();
        if finished {
            std::fs::write(dir.join("eval/evaluation.json"), "{}").unwrap();
            std::fs::write(dir.join("eval/objects.png"), "png").unwrap();
        }
    }
    std::fs::write(out.join("stages.json"), "{}").unwrap();
    std::fs::create_dir_all(out.join("dataset")).unwrap();
    std::fs::write(out.join("dataset/manifest.json"), "{}").unwrap();
    // The policy study: its tables and figures are kept, its demonstrations, policy weights
    // and recordings are not.
    let policy = out.join("policy");
    for d in [
        "figures",
        "demos/insertion",
        "recordings",
        "runs/insertion/vision/run-0/eval",
    ] {
        std::fs::create_dir_all(policy.join(d)).unwrap();
    }
    for (f, text) in [
        ("study.md", "# Policy study"),
        ("study.json", "{}"),
        ("figures/transfer-insertion.png", "png"),
        ("demos/insertion/demos.json", "{}"),
        ("recordings/insertion.rrd", "rrd"),
        ("runs/insertion/vision/run-0/run.json", "{}"),
        ("runs/insertion/vision/run-0/policy.safetensors", "weights"),
        ("runs/insertion/vision/run-0/eval/eflesh.json", "{}"),
    ] {
        std::fs::write(policy.join(f), text).unwrap();
    }
    let kept = tmp.path().join("kept");
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/keep-results");
    let stdout = ok(&Command::new("bash")
        .arg(&script)
        .args([&out, &kept])
        .output()
        .unwrap());
    for (run, finished) in runs {
        let dir = kept.join(run);
        assert_eq!(dir.join("run.json").exists(), finished, "{run}");
        assert_eq!(dir.join("eval/objects.png").exists(), finished, "{run}");
        assert!(!dir.join("model.safetensors").exists(), "{run}");
        assert_eq!(
            stdout.contains(&format!("not kept (not finished): {run}/")),
            !finished,
            "{run}: {stdout}"
        );
    }
    assert!(kept.join("stages.json").exists());
    assert!(!kept.join("dataset").exists());
    let policy = kept.join("policy");
    for f in [
        "study.md",
        "study.json",
        "figures/transfer-insertion.png",
        "runs/insertion/vision/run-0/run.json",
        "runs/insertion/vision/run-0/eval/eflesh.json",
    ] {
        assert!(policy.join(f).exists(), "{f} not kept");
    }
    for f in [
        "demos",
        "recordings",
        "runs/insertion/vision/run-0/policy.safetensors",
    ] {
        assert!(!policy.join(f).exists(), "{f} kept");
    }
}
