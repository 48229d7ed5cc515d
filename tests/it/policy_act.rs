//! ACT policies on demonstrations: a small ACT overfits one demonstration and, rolled out
//! from that demonstration's scene, succeeds; a resumed run equals an uninterrupted one;
//! deployment with another sensor swaps only the tactile encoder (or the contact detector)
//! and refuses an encoder of another TactX run; the contact detector is fitted on training
//! episodes only; bad input is one clear line.

use crate::common::{err_line, ok};

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use sensor_models::SensorKind;
use tactx::config::{Experiment, PolicyConfig};
use tactx::imitation::Variant;
use tactx::imitation::checkpoint::{read_policy_meta, weights_sha256};
use tactx::imitation::deploy::{ActPolicy, Execution, deployment_tactile};
use tactx::imitation::trainer::{PolicyRun, PolicyTrainOptions, fit_contact, train_policy};
use tactx::train::Backend;

/// One pick-and-place demonstration through eFlesh and FlexiTac, a tiny ACT.
const PRESET: &str = r#"seed = 5
[grasp]
episodes_per_indentor = 1
[tasks.pick_and_place]
time_limit_s = 9.0
[demos]
episodes = 1
sensors = ["eflesh", "flexitac"]
[policy]
steps = 400
batch_size = 8
learning_rate = 1e-3
checkpoint_every = 200
[policy.model]
hidden = 32
heads = 4
encoder_layers = 2
decoder_layers = 2
cvae_layers = 2
ffn = 64
dropout = 0.0
latent_dim = 4
chunk = 16
backbone_widths = [4, 8, 8, 16]
backbone_blocks = [1, 1, 1, 1]
tactile_hidden = [16, 32]
"#;

pub(crate) fn assets() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets")
}

fn tactx(args: &[&str]) -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_tactx"));
    c.args(args).args(["--assets", assets().to_str().unwrap()]);
    c
}

/// The preset and its one demonstration, written once per test process (the tests read them,
/// none writes into them); it succeeds.
pub(crate) fn demos() -> (&'static Path, &'static Path) {
    static DEMOS: OnceLock<(PathBuf, PathBuf)> = OnceLock::new();
    let (cfg, out) = DEMOS.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("tactx-policy-demos-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let (cfg, out, line) = demos_of(&dir, PRESET);
        assert!(line.contains("1 succeeded"), "{line}");
        (cfg, out)
    });
    (cfg, out)
}

/// Writes the preset `text` and its demonstrations under `dir`; returns the preset, the
/// folder and `tactx demos`' summary line.
fn demos_of(dir: &Path, text: &str) -> (PathBuf, PathBuf, String) {
    let cfg = dir.join("preset.toml");
    std::fs::write(&cfg, text).unwrap();
    let out = dir.join("demos");
    let o = tactx(&[
        "demos",
        "--config",
        cfg.to_str().unwrap(),
        "--task",
        "pick_and_place",
        "--out",
        out.to_str().unwrap(),
    ])
    .output()
    .unwrap();
    (cfg, out, ok(&o))
}

pub(crate) fn policy_config() -> PolicyConfig {
    Experiment::from_text(PRESET, Path::new("preset.toml"))
        .unwrap()
        .policy
        .unwrap()
}

pub(crate) fn daimon() -> sensor_models::daimon::DaimonParams {
    let (_, sensors) =
        tactx::policy::load_assets(&tactx::assets::AssetPaths::new(assets())).unwrap();
    sensors.daimon.params().clone()
}

pub(crate) fn opts() -> PolicyTrainOptions {
    PolicyTrainOptions {
        tactx_run: None,
        seed: None,
        resume: false,
        stop_after: None,
        backend: Backend::Flex,
        progress: false,
    }
}

/// The small ACT trained 1,200 steps on the one demonstration through `sensor` (raw tokens)
/// into `dir`/run, which it returns; its training L1 must fall at least 10x.
pub(crate) fn overfit(dir: &Path, sensor: SensorKind) -> PathBuf {
    let (_, demos) = demos();
    let mut cfg = policy_config();
    cfg.steps = 1200;
    let run = dir.join("run");
    let s = train_policy(&cfg, demos, Variant::Raw, sensor, &run, &opts(), &daimon()).unwrap();
    assert!(s.finished);
    let (first, last) = (s.metrics[0].l1, s.metrics.last().unwrap().l1);
    eprintln!("overfitting one demonstration through {sensor}: L1 {first:.4} -> {last:.4}");
    assert!(
        last * 10.0 <= first,
        "training L1 fell from {first:.4} to {last:.4}, less than 10x"
    );
    run
}

#[test]
fn a_small_act_overfits_one_demonstration_and_replays_it_in_closed_loop() {
    let dir = tempfile::tempdir().unwrap();
    // Through eFlesh, a sensor without memory. Through FlexiTac, whose film creeps under load,
    // the same policy once failed its replay; `policy_flexitac` is the experiment that looked
    // into it (it no longer fails; the closed loop drifts from the demonstration before any
    // touch either way).
    let run = overfit(dir.path(), SensorKind::EFlesh);
    // Rolled out from the demonstration's own scene (episode 0 of the preset's seed).
    let paths = tactx::assets::AssetPaths::new(assets());
    let (arm, sensors) = tactx::policy::load_assets(&paths).unwrap();
    let meta = read_policy_meta(&PolicyRun(run.clone()).policy()).unwrap();
    let view = tactx::imitation::PresetView::of(&meta.preset, &run).unwrap();
    let device = Backend::Flex.device().unwrap();
    let mut policy = ActPolicy::load(
        &PolicyRun(run).policy(),
        SensorKind::EFlesh,
        None,
        sensors.daimon.params(),
        Execution::Ensemble(0.01),
        &device,
    )
    .unwrap();
    let observe = [SensorKind::EFlesh];
    let h = tactx::policy::rollout::Harness {
        arm: &arm,
        tasks: &view.tasks,
        task: sim::task::TaskKind::PickAndPlace,
        seed: view.seed,
        sensors: &sensors,
        observe: &observe,
        cameras: Some(&view.cameras),
    };
    let o = tactx::policy::rollout::run_episode(&h, &mut policy, 0, false, None).unwrap();
    assert!(
        o.success,
        "the overfitted policy failed its own demonstration ({o:?})"
    );
}

#[test]
fn a_resumed_run_equals_an_uninterrupted_one() {
    let dir = tempfile::tempdir().unwrap();
    let (_, demos) = demos();
    let mut cfg = policy_config();
    cfg.steps = 6;
    cfg.checkpoint_every = 3;
    let train = |out: &Path, stop: Option<usize>, resume: bool| {
        let o = PolicyTrainOptions {
            stop_after: stop,
            resume,
            ..opts()
        };
        let v = Variant::Contact;
        train_policy(&cfg, &demos, v, SensorKind::EFlesh, out, &o, &daimon()).unwrap()
    };
    let (a, b) = (dir.path().join("a"), dir.path().join("b"));
    assert!(train(&a, None, false).finished);
    assert!(!train(&b, Some(3), false).finished);
    // Without --resume an existing run is refused.
    let e = train_policy(
        &cfg,
        &demos,
        Variant::Contact,
        SensorKind::EFlesh,
        &b,
        &opts(),
        &daimon(),
    );
    assert!(e.unwrap_err().to_string().contains("--resume"));
    assert!(train(&b, None, true).finished);
    let device = Backend::Flex.device().unwrap();
    let load = |p: &Path| {
        tactx::imitation::checkpoint::load_policy(&PolicyRun(p.into()).policy(), &device).unwrap()
    };
    let ((ma, meta_a), (mb, meta_b)) = (load(&a), load(&b));
    assert_eq!(weights_sha256(&ma), weights_sha256(&mb));
    assert_eq!(meta_a, meta_b);
    let lines = |p: &Path| std::fs::read_to_string(PolicyRun(p.into()).metrics()).unwrap();
    let strip = |t: String| -> Vec<String> {
        t.lines()
            .map(|l| {
                let mut v: serde_json::Value = serde_json::from_str(l).unwrap();
                v.as_object_mut().unwrap().remove("seconds");
                v.to_string()
            })
            .collect()
    };
    assert_eq!(strip(lines(&a)), strip(lines(&b)));
}

/// A TactX run folder of untrained encoders in latent space `space`.
fn tactx_run(dir: &Path, space: &str) -> PathBuf {
    use tactx::train::checkpoint::save_encoder;
    let run = dir.join(format!("tactx-{space}"));
    let device = Backend::Flex.device().unwrap();
    let exp = Experiment::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/ci.toml"))
        .unwrap();
    let cfg = exp.train.unwrap().model;
    let model = tactx::train::seeded_init(
        &device,
        space
            .bytes()
            .fold(11u64, |h, b| h.wrapping_mul(31) ^ b as u64),
        || cfg.init(&device),
    );
    let norm = tactx::train::data::Normalization {
        daimon_mean: [0.0; 3],
        daimon_std: [1.0; 3],
        eflesh_mean: [0.0; 15],
        eflesh_std: [100.0; 15],
        flexitac_mean: 0.0,
        flexitac_std: 1.0,
        frames: [1, 1, 1],
    };
    for k in SensorKind::ALL {
        let path = tactx::train::trainer::RunDir(run.clone()).encoder(k);
        save_encoder(&model, k, &cfg, &norm, space, &path).unwrap();
    }
    run
}

#[test]
fn deployment_swaps_only_the_tactile_encoder_or_detector() {
    let dir = tempfile::tempdir().unwrap();
    let (_, demos) = demos();
    let mut cfg = policy_config();
    cfg.steps = 2;
    let a = tactx_run(dir.path(), "aaaaaaaaaaaaaaaa");
    let b = tactx_run(dir.path(), "bbbbbbbbbbbbbbbb");
    let run = dir.path().join("tactx-policy");
    let o = PolicyTrainOptions {
        tactx_run: Some(a.clone()),
        ..opts()
    };
    train_policy(
        &cfg,
        &demos,
        Variant::Tactx,
        SensorKind::EFlesh,
        &run,
        &o,
        &daimon(),
    )
    .unwrap();
    let file = PolicyRun(run).policy();
    let device = Backend::Flex.device().unwrap();
    let load = |k: SensorKind, enc: Option<&Path>| {
        ActPolicy::load(&file, k, enc, &daimon(), Execution::OpenLoop, &device)
    };
    let own = load(SensorKind::EFlesh, None).unwrap();
    let swapped = load(SensorKind::FlexiTac, Some(&a)).unwrap();
    assert_eq!(own.weights_sha256(), swapped.weights_sha256());
    assert_eq!(swapped.observes(), vec![SensorKind::FlexiTac]);
    let e = format!("{:#}", load(SensorKind::FlexiTac, Some(&b)).unwrap_err());
    assert!(e.contains("another TactX run") && !e.contains('\n'), "{e}");

    // A contact policy swaps its (baseline, threshold) pair; a raw one refuses the swap.
    let contact = dir.path().join("contact-policy");
    train_policy(
        &cfg,
        &demos,
        Variant::Contact,
        SensorKind::EFlesh,
        &contact,
        &opts(),
        &daimon(),
    )
    .unwrap();
    let meta = read_policy_meta(&PolicyRun(contact).policy()).unwrap();
    let sensors: Vec<SensorKind> = meta.contact.iter().map(|d| d.sensor).collect();
    assert_eq!(sensors, vec![SensorKind::EFlesh, SensorKind::FlexiTac]);
    let t = deployment_tactile(&meta, SensorKind::FlexiTac, None, &daimon(), &device).unwrap();
    assert_eq!(t.sensor(), Some(SensorKind::FlexiTac));
    let e = deployment_tactile(&meta, SensorKind::Daimon, None, &daimon(), &device).unwrap_err();
    assert!(e.to_string().contains("no daimon contact detector"), "{e}");
    let mut raw = meta.clone();
    raw.variant = Variant::Raw;
    let e = deployment_tactile(&raw, SensorKind::FlexiTac, None, &daimon(), &device).unwrap_err();
    assert!(
        e.to_string().contains("cannot be deployed with flexitac"),
        "{e}"
    );
}

#[test]
fn the_contact_detector_is_fitted_on_training_episodes_only() {
    use dataset::episodes::{DemoManifest, DemoWriter, EpisodeData, PADDED};
    use sensor_models::{EFleshObservation, Observation};
    let dir = tempfile::tempdir().unwrap();
    let header = DemoManifest {
        format: dataset::episodes::DEMOS_FORMAT.into(),
        task: "pick_and_place".into(),
        policy: "expert".into(),
        config: "seed = 1".into(),
        settings: "seed = 1".into(),
        config_sha256: "0".repeat(64),
        control_hz: 30.0,
        sensors: vec![SensorKind::EFlesh],
        cameras: Vec::new(),
        episodes: Vec::new(),
    };
    // Episode 0 (succeeded): untouched at 0 uT, touched at 10. Episode 1 (failed): 1000 uT.
    let episode = |values: &[(f32, bool)]| {
        let obs = |v: f32| Observation::EFlesh(EFleshObservation { field_ut: [v; 15] });
        let n = values.len();
        EpisodeData {
            time: (0..n).map(|t| t as f64).collect(),
            state: vec![[0.0; PADDED]; n],
            action: vec![[0.0; PADDED]; n],
            normal_force: values
                .iter()
                .map(|&(_, t)| [if t { 1.0 } else { 0.0 }; 2])
                .collect(),
            object_pose: vec![[0.0; 7]; n],
            obs: vec![(
                SensorKind::EFlesh,
                [
                    values.iter().map(|&(v, _)| obs(v)).collect(),
                    values.iter().map(|&(v, _)| obs(v)).collect(),
                ],
            )],
            images: Vec::new(),
        }
    };
    let w = DemoWriter::open(dir.path(), header).unwrap();
    let a = w
        .write(
            0,
            &episode(&[(0.0, false), (10.0, true), (10.0, true)]),
            true,
        )
        .unwrap();
    let b = w
        .write(1, &episode(&[(1000.0, false), (0.0, true)]), false)
        .unwrap();
    w.finish(vec![a, b]).unwrap();
    let d = &fit_contact(dir.path(), false).unwrap()[0];
    assert!(d.baseline.iter().all(|&v| v == 0.0), "{:?}", d.baseline);
    assert_eq!((d.threshold, d.frames), (5.0, [4, 2]));
    // With the failed episode, its frames would move the baseline.
    let all = &fit_contact(dir.path(), true).unwrap()[0];
    assert!(all.baseline[0] > 100.0);
}

#[test]
fn bad_input_is_one_clear_line() {
    let dir = tempfile::tempdir().unwrap();
    let (cfg, demos) = demos();
    let run = dir.path().join("raw");
    let train = |variant: &str, extra: &[&str]| {
        let mut a = vec![
            "policy",
            "train",
            "--config",
            cfg.to_str().unwrap(),
            "--demos",
            demos.to_str().unwrap(),
            "--variant",
            variant,
            "--sensor",
            "flexitac",
            "--out",
            run.to_str().unwrap(),
            "--steps",
            "2",
        ];
        a.extend_from_slice(extra);
        tactx(&a).output().unwrap()
    };
    ok(&train("raw", &[]));
    // Demonstrations of another task than asked for.
    let e = err_line(&train("raw", &["--task", "wiping"]));
    assert!(
        e.contains("demonstrations of pick_and_place, not of wiping"),
        "{e}"
    );
    // Resumed with another variant.
    let e = err_line(&train("contact", &["--resume"]));
    assert!(e.contains("cannot be resumed"), "{e}");
    // A raw FlexiTac policy deployed with eFlesh.
    let eval = |extra: &[&str]| {
        let mut a = vec![
            "policy",
            "eval",
            "--run",
            run.to_str().unwrap(),
            "--episodes",
            "1",
        ];
        a.extend_from_slice(extra);
        tactx(&a).output().unwrap()
    };
    let e = err_line(&eval(&["--deploy-sensor", "eflesh"]));
    assert!(e.contains("cannot be deployed with eflesh"), "{e}");
    // A pick-and-place policy scored on insertion.
    let e = err_line(&eval(&["--task", "insertion"]));
    assert!(e.contains("cannot be scored on insertion"), "{e}");
    // A TactX policy without a TactX run; a demos folder that is not one.
    let e = err_line(
        &tactx(&[
            "policy",
            "train",
            "--config",
            cfg.to_str().unwrap(),
            "--demos",
            demos.to_str().unwrap(),
            "--variant",
            "tactx",
            "--sensor",
            "eflesh",
            "--out",
            dir.path().join("t").to_str().unwrap(),
        ])
        .output()
        .unwrap(),
    );
    assert!(e.contains("--tactx-run"), "{e}");
    let e = err_line(
        &tactx(&[
            "policy",
            "train",
            "--config",
            cfg.to_str().unwrap(),
            "--demos",
            dir.path().to_str().unwrap(),
            "--variant",
            "vision",
            "--sensor",
            "eflesh",
            "--out",
            dir.path().join("v").to_str().unwrap(),
        ])
        .output()
        .unwrap(),
    );
    assert!(e.contains("demos.json"), "{e}");
    // A policy file that is a TactX encoder.
    let a = tactx_run(dir.path(), "cccccccccccccccc");
    let enc = tactx::train::trainer::RunDir(a).encoder(SensorKind::EFlesh);
    let e = err_line(
        &tactx(&["policy", "eval", "--run", enc.to_str().unwrap()])
            .output()
            .unwrap(),
    );
    assert!(e.contains("expected an ACT policy"), "{e}");
}

#[test]
fn the_study_scores_every_deployment_and_lays_out_the_papers_tables() {
    let dir = tempfile::tempdir().unwrap();
    // Two-second episodes: the demonstration fails and is trained on all the same.
    let text = PRESET
        .replace("time_limit_s = 9.0", "time_limit_s = 2.0")
        .replace(
            "[policy.model]",
            "include_failed = true\n[policy.study]\ntasks = [\"pick_and_place\", \
         \"pick_and_place_ood\"]\nsensors = [\"eflesh\", \"flexitac\"]\nvariants = \
         [\"vision\", \"tactx\"]\nruns = 1\nrollouts = 1\n[policy.model]",
        );
    let text = text.replace("steps = 400", "steps = 2");
    let exp = Experiment::from_text(&text, Path::new("preset.toml")).unwrap();
    let tactx = tactx_run(dir.path(), "dddddddddddddddd");
    let opts = tactx::imitation::study::StudyOptions {
        assets: tactx::assets::AssetPaths::new(assets()),
        backend: Backend::Flex,
        progress: false,
        jobs: 1,
    };
    let log = std::sync::Mutex::new(Vec::new());
    let record = |s: String, _: f64, skipped: bool| {
        log.lock().unwrap().push((s, skipped));
        Ok(())
    };
    let r = tactx::imitation::study::run_study(&exp, &text, dir.path(), &tactx, &opts, &record)
        .unwrap();
    let log = log.into_inner().unwrap();
    // Vision once (its score stands for every direction); TactX from each source to both.
    let mut got: Vec<String> = r
        .scores
        .iter()
        .map(|s| format!("{} {} {}->{}", s.setting, s.variant, s.source, s.deploy))
        .collect();
    got.sort();
    let want = [
        "pick_and_place tactx eflesh->eflesh",
        "pick_and_place tactx eflesh->flexitac",
        "pick_and_place tactx flexitac->eflesh",
        "pick_and_place tactx flexitac->flexitac",
        "pick_and_place vision eflesh->eflesh",
        "pick_and_place_ood tactx eflesh->eflesh",
        "pick_and_place_ood tactx eflesh->flexitac",
        "pick_and_place_ood tactx flexitac->eflesh",
        "pick_and_place_ood tactx flexitac->flexitac",
        "pick_and_place_ood vision eflesh->eflesh",
    ];
    assert_eq!(got, want);
    assert!(r.scores.iter().all(|s| s.rollouts == 1));
    let md = std::fs::read_to_string(dir.path().join("policy/study.md")).unwrap();
    for row in [
        "| TactX / eFlesh -> FlexiTac |",
        "| Vision / FlexiTac -> eFlesh |",
        "| Vision + TactX / eFlesh |",
        "| tactx |",
    ] {
        assert!(md.contains(row), "{row} missing:\n{md}");
    }
    // The paper's numbers beside ours: TactX E -> F on pick-and-place is 1.3 ± 0.9 there.
    assert!(md.contains("(1.3 ± 0.9)"), "{md}");
    assert!(
        dir.path()
            .join("policy/figures/transfer-pick_and_place.png")
            .exists()
    );
    // One recorded rollout per setting: the first TactX transfer.
    let rrd = dir
        .path()
        .join("policy/recordings/pick_and_place_ood-tactx-eflesh-to-flexitac.rrd");
    assert!(
        std::fs::metadata(&rrd).unwrap().len() > 1000,
        "{}",
        rrd.display()
    );
    // The report lists each recording with its policy, direction and outcome.
    let md = std::fs::read_to_string(dir.path().join("policy/study.md")).unwrap();
    let rec = r
        .recordings
        .iter()
        .find(|c| c.file == "pick_and_place_ood-tactx-eflesh-to-flexitac.rrd")
        .expect("the recording is in the report");
    let outcome = if rec.success { "succeeded" } else { "failed" };
    let row = format!(
        "| `recordings/pick_and_place_ood-tactx-eflesh-to-flexitac.rrd` | pick_and_place_ood | \
         tactx | eFlesh -> FlexiTac | {outcome} after {} steps |",
        rec.steps
    );
    assert!(md.contains(&row), "{row} missing:\n{md}");
    assert_eq!(r.recordings.len(), 2, "one per setting");
    // A rerun skips every finished piece.
    let log2 = std::sync::Mutex::new(Vec::new());
    let record2 = |s: String, _: f64, skipped: bool| {
        log2.lock().unwrap().push((s, skipped));
        Ok(())
    };
    let r2 = tactx::imitation::study::run_study(&exp, &text, dir.path(), &tactx, &opts, &record2)
        .unwrap();
    let log2 = log2.into_inner().unwrap();
    assert_eq!(r2, r);
    assert!(log2.iter().all(|(_, skipped)| *skipped), "{log2:?}");
    assert_eq!(log2.len(), log.len());
    // Two pieces at a time on one thread each (`--jobs 2`), in a new folder with the same
    // TactX encoders: every policy, score and recorded rollout is the same to the bit.
    let par = dir.path().join("par");
    let popts = tactx::imitation::study::StudyOptions { jobs: 2, ..opts };
    let quiet = |_: String, _: f64, _: bool| Ok(());
    let r3 = tactx::imitation::study::run_study(&exp, &text, &par, &tactx, &popts, &quiet).unwrap();
    assert_eq!(r3, r);
    for run in [
        "pick_and_place/vision/run-0",
        "pick_and_place/tactx-flexitac/run-0",
    ] {
        // The policy file (ACT weights and header, sorted) to the byte.
        let weights = |root: &Path| {
            let file = root
                .join("policy/runs")
                .join(run)
                .join("policy.safetensors");
            std::fs::read(file).unwrap()
        };
        assert!(weights(&par) == weights(dir.path()), "{run}: other bytes");
    }
}

#[test]
fn a_raw_daimon_policy_reads_composites_through_its_own_backbone() {
    let dir = tempfile::tempdir().unwrap();
    // Two-second episodes seen through Daimon, composites shrunk to 24 x 32.
    let text = PRESET
        .replace("time_limit_s = 9.0", "time_limit_s = 2.0")
        .replace(
            "sensors = [\"eflesh\", \"flexitac\"]",
            "sensors = [\"daimon\"]",
        )
        .replace(
            "steps = 400",
            "steps = 3\ninclude_failed = true\ndaimon_composite = [24, 32]",
        );
    let (cfg, demos, _) = demos_of(dir.path(), &text);
    let run = dir.path().join("raw-daimon");
    let pcfg = Experiment::from_text(&text, &cfg).unwrap().policy.unwrap();
    let s = train_policy(
        &pcfg,
        &demos,
        Variant::Raw,
        SensorKind::Daimon,
        &run,
        &opts(),
        &daimon(),
    )
    .unwrap();
    assert!(s.finished && s.metrics.iter().all(|m| m.l1.is_finite()));
    let meta = read_policy_meta(&PolicyRun(run.clone()).policy()).unwrap();
    assert!(matches!(meta.act.tactile, act::TactileConfig::Image { .. }));
    let o = ok(&tactx(&[
        "policy",
        "eval",
        "--run",
        run.to_str().unwrap(),
        "--episodes",
        "1",
    ])
    .output()
    .unwrap());
    assert!(
        o.contains("| pick_and_place | act-raw (daimon -> daimon) | daimon | 1 |"),
        "{o}"
    );
}
