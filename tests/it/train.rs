//! `tactx train` and `tactx encode` end to end at tiny scale: the losses fall and paired
//! latents align beyond an untrained model's, an interrupted run resumes to the identical
//! result, encoders load one sensor at a time and refuse the wrong sensor, and the encoded
//! latents are readable from Python.

use crate::common::{err_line, ok, pair_dataset};

use std::process::Command;

use burn::module::Module;
use sensor_models::SensorKind;
use tactx::dataset::manifest::Split;
use tactx::dataset::pairing::PairDataset;
use tactx::train::checkpoint::DeployedEncoder;
use tactx::train::data::TrainData;
use tactx::train::trainer::{self, RunDir, TrainOptions};
use tactx::train::{Backend, TrainConfig};

/// A network of the paper's structure small enough for a debug-build test.
const TRAIN: &str = r#"
[train]
epochs = 12
batch_size = 16
learning_rate = 1e-3
checkpoint_every = 2
keep_checkpoints = 2

[train.loss]
beta_warmup_epochs = 2
alpha_warmup_epochs = 2
temperature = 0.1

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

fn exe() -> &'static str {
    env!("CARGO_BIN_EXE_tactx")
}

fn config(epochs: usize) -> TrainConfig {
    let exp: toml::Value = toml::from_str(TRAIN).unwrap();
    let mut cfg: TrainConfig = exp["train"].clone().try_into().unwrap();
    cfg.epochs = epochs;
    cfg
}

fn opts() -> TrainOptions {
    TrainOptions {
        resume: false,
        stop_after: None,
        backend: Backend::Flex,
        progress: false,
    }
}

#[test]
fn training_lowers_the_losses_and_aligns_pairs_beyond_an_untrained_model() {
    let cfg = config(12);
    let tmp = tempfile::tempdir().unwrap();
    let run = tmp.path().join("run");
    let s = trainer::train(&cfg, 42, pair_dataset(), &run, &opts()).unwrap();
    assert!(s.finished);
    assert_eq!(s.epochs.len(), 12);
    let (first, last) = (&s.epochs[0], s.epochs.last().unwrap());
    // The latent diagnostics of every epoch: each sensor on training and validation frames,
    // a KL that sums its per-dimension parts, at most d active units, reconstruction beside
    // the training-mean predictor.
    for m in &s.epochs {
        let l = m.latent.as_ref().expect("diagnostics every epoch");
        for per in [&l.train, &l.val] {
            for (kind, d) in per.iter() {
                let d = d
                    .as_ref()
                    .unwrap_or_else(|| panic!("{kind}: no diagnostics"));
                assert!(d.frames >= 2);
                assert_eq!(d.kl_per_dim.len(), cfg.model.latent_dim);
                assert!((d.kl - d.kl_per_dim.iter().sum::<f64>()).abs() < 1e-9);
                assert!(
                    d.kl_per_dim.iter().all(|k| *k >= -1e-6),
                    "{kind}: {:?}",
                    d.kl_per_dim
                );
                assert!(d.active_units <= cfg.model.latent_dim);
                assert!(d.recon_self.unwrap().is_finite() && d.recon_mean_predictor > 0.0);
            }
        }
    }
    let text = std::fs::read_to_string(run.join("metrics.jsonl")).unwrap();
    assert!(
        text.lines().all(|l| l.contains("\"active_units\"")),
        "{text}"
    );
    for m in &s.epochs {
        assert!(m.train_total.is_finite() && m.val_total.is_finite());
    }
    for (pair, t0) in &first.train {
        let t1 = &last.train[pair];
        assert!(
            t1.recon_self.unwrap() < 0.9 * t0.recon_self.unwrap(),
            "{pair}: self-reconstruction {:?} -> {:?}",
            t0.recon_self,
            t1.recon_self
        );
        assert!(
            t1.recon_cross.unwrap() < t0.recon_cross.unwrap(),
            "{pair}: cross-reconstruction {:?} -> {:?}",
            t0.recon_cross,
            t1.recon_cross
        );
        // NT-Xent is weighted from epoch 1 on; it must have fallen since.
        assert!(
            t1.align < s.epochs[1].train[pair].align,
            "{pair}: alignment {} -> {}",
            s.epochs[1].train[pair].align,
            t1.align
        );
    }

    // Positive-pair cosine (z = mu) against the untrained model of the same seed: on the
    // training contacts for every pair dataset, and on the unseen validation trajectories on
    // average (a few trajectories per pair dataset here, so one pair may not generalize).
    let device = Backend::Flex.device().unwrap();
    let data = TrainData::open(pair_dataset(), &cfg.pairs, cfg.model.daimon_resolution).unwrap();
    let norm =
        tactx::train::data::read_normalization(&RunDir(run.clone()).normalization()).unwrap();
    let w = cfg.loss.weights(0);
    let untrained = trainer::initial_model(&cfg, 42, &device.clone().autodiff()).valid();
    let (trained, _) =
        tactx::train::checkpoint::load_model(&RunDir(run.clone()).model(), None, &device).unwrap();
    let cos = |m, split| {
        trainer::validate(m, &data, &norm, &cfg.loss, w, 16, split)
            .into_iter()
            .map(|(k, t)| (k, t.cosine))
            .collect::<Vec<_>>()
    };
    let (tr0, tr1) = (cos(&untrained, Split::Train), cos(&trained, Split::Train));
    let (va0, va1) = (cos(&untrained, Split::Val), cos(&trained, Split::Val));
    eprintln!("positive-pair cosine, train {tr0:?} -> {tr1:?}; val {va0:?} -> {va1:?}");
    for ((pair, b), (_, a)) in tr0.iter().zip(&tr1) {
        assert!(
            a > &(b + 0.2),
            "{pair}: train cosine untrained {b} trained {a}"
        );
    }
    let mean = |v: &[(PairDataset, f64)]| v.iter().map(|x| x.1).sum::<f64>() / v.len() as f64;
    assert!(
        mean(&va1) > mean(&va0) + 0.1,
        "val cosine untrained {va0:?} trained {va1:?}"
    );
    assert_eq!(
        va1,
        last.val
            .iter()
            .map(|(k, t)| (*k, t.cosine))
            .collect::<Vec<_>>()
    );

    // Each encoder loads on its own and encodes; the wrong sensor and a whole-model file
    // are refused with a message.
    let rd = RunDir(run.clone());
    for kind in SensorKind::ALL {
        let enc = DeployedEncoder::load(&rd.encoder(kind), kind, &device).unwrap();
        assert_eq!(enc.kind, kind);
        // The three encoders name one latent space: the run's.
        let run_json = std::fs::read(rd.run_json()).unwrap();
        let space = tactx::train::checkpoint::latent_space_id(&run_json);
        assert_eq!(space.len(), 16);
        assert_eq!(enc.latent_space.as_deref(), Some(space.as_str()));
        let pair = data
            .pairs
            .iter()
            .find(|p| p.pair.sensors().contains(&kind))
            .unwrap();
        let obs: Vec<_> = pair.val[..3]
            .iter()
            .map(|f| data.observation(kind, pair.pair, *f))
            .collect();
        let refs: Vec<_> = obs.iter().collect();
        let z = enc.encode(&refs).unwrap();
        assert_eq!((z.len(), z[0].len()), (3, 16));
        assert!(z.iter().flatten().all(|v| v.is_finite()));
        let other = SensorKind::ALL.into_iter().find(|k| *k != kind).unwrap();
        let e = DeployedEncoder::load(&rd.encoder(kind), other, &device).unwrap_err();
        assert!(
            format!("{e:#}").contains(&format!("is the {} encoder", kind.name())),
            "{e:#}"
        );
        let wrong: Vec<_> = pair.val[..1]
            .iter()
            .map(|f| {
                let [a, b] = data.observations(pair.pair, *f);
                if a.kind() == kind { b } else { a }
            })
            .collect();
        assert!(enc.encode(&wrong.iter().collect::<Vec<_>>()).is_err());
    }
    let e = DeployedEncoder::load(&rd.model(), SensorKind::Daimon, &device).unwrap_err();
    assert!(
        format!("{e:#}").contains("expected a one-sensor encoder"),
        "{e:#}"
    );
    // Another architecture: refused by its config, and weights that do not fit the config
    // they claim are refused by the loader, not a panic.
    let mut other = cfg.model.clone();
    other.daimon_widths = vec![8, 32];
    let e = tactx::train::checkpoint::load_model(&rd.model(), Some(&other), &device).unwrap_err();
    assert!(format!("{e:#}").contains("another architecture"), "{e:#}");
    let forged = tmp.path().join("forged.safetensors");
    tactx::train::checkpoint::save_encoder(
        &trained,
        SensorKind::Daimon,
        &other,
        &norm,
        "forged",
        &forged,
    )
    .unwrap();
    let e = DeployedEncoder::load(&forged, SensorKind::Daimon, &device).unwrap_err();
    assert!(
        format!("{e:#}").contains("does not fit the architecture"),
        "{e:#}"
    );
    assert!(rd.metrics().exists());
    #[cfg(feature = "rerun")]
    assert!(rd.recording().exists());
}

#[test]
fn an_interrupted_run_resumes_to_the_uninterrupted_result() {
    let cfg = config(4);
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    let full = trainer::train(&cfg, 42, pair_dataset(), &a, &opts()).unwrap();
    let cut = trainer::train(
        &cfg,
        42,
        pair_dataset(),
        &b,
        &TrainOptions {
            stop_after: Some(2),
            ..opts()
        },
    )
    .unwrap();
    assert!(!cut.finished);
    assert_eq!(cut.epochs.len(), 2);
    // Without --resume the folder is refused.
    let e = trainer::train(&cfg, 42, pair_dataset(), &b, &opts()).unwrap_err();
    assert!(format!("{e:#}").contains("--resume"), "{e:#}");
    // Another seed cannot continue it.
    let e = trainer::train(
        &cfg,
        43,
        pair_dataset(),
        &b,
        &TrainOptions {
            resume: true,
            ..opts()
        },
    )
    .unwrap_err();
    assert!(
        format!("{e:#}").contains("another training config or seed"),
        "{e:#}"
    );
    let resumed = trainer::train(
        &cfg,
        42,
        pair_dataset(),
        &b,
        &TrainOptions {
            resume: true,
            ..opts()
        },
    )
    .unwrap();
    assert!(resumed.finished);
    let strip = |v: &[trainer::EpochMetrics]| -> Vec<trainer::EpochMetrics> {
        v.iter()
            .cloned()
            .map(|mut m| {
                m.seconds = 0.0;
                m
            })
            .collect()
    };
    assert_eq!(strip(&full.epochs), strip(&resumed.epochs));
    let (ra, rb) = (RunDir(a), RunDir(b));
    // Every tensor bit-identical (the file's bytes may differ only in metadata order).
    let (fa, fb) = (
        std::fs::read(ra.model()).unwrap(),
        std::fs::read(rb.model()).unwrap(),
    );
    let (ta, tb) = (
        safetensors::SafeTensors::deserialize(&fa).unwrap(),
        safetensors::SafeTensors::deserialize(&fb).unwrap(),
    );
    let mut names = ta.names();
    names.sort();
    let mut names_b = tb.names();
    names_b.sort();
    assert_eq!(names, names_b);
    assert!(names.len() > 50, "{}", names.len());
    for n in names {
        assert_eq!(
            ta.tensor(n).unwrap().data(),
            tb.tensor(n).unwrap().data(),
            "{n}: the resumed model differs"
        );
    }
}

#[test]
fn train_and_encode_from_the_command_line() {
    let tmp = tempfile::tempdir().unwrap();
    let preset = tmp.path().join("tiny.toml");
    std::fs::write(
        &preset,
        format!("seed = 42\n[grasp]\nepisodes_per_indentor = 1\n{TRAIN}"),
    )
    .unwrap();
    let run = tmp.path().join("run");
    let train = |extra: &[&str]| {
        Command::new(exe())
            .args(["train", "--config", preset.to_str().unwrap()])
            .args(["--dataset", pair_dataset().to_str().unwrap()])
            .args(["--out", run.to_str().unwrap(), "--epochs", "2"])
            .args(extra)
            .output()
            .unwrap()
    };
    // The transitive test's selection: D and F never shown together.
    let out = ok(&train(&["--objective", "l2_align", "--pairs", "D_DE,D_EF"]));
    assert!(out.contains("trained 2 epochs (l2_align)"), "{out}");
    let lines = std::fs::read_to_string(run.join("metrics.jsonl")).unwrap();
    assert_eq!(lines.lines().count(), 2);
    for line in lines.lines() {
        let m: tactx::train::trainer::EpochMetrics = serde_json::from_str(line).unwrap();
        let pairs: Vec<&PairDataset> = m.train.keys().collect();
        assert_eq!(pairs, [&PairDataset::De, &PairDataset::Ef]);
        assert_eq!(m.val.keys().collect::<Vec<_>>(), pairs);
    }
    let e = err_line(&train(&[]));
    assert!(e.contains("--resume"), "{e}");
    let out = train(&["--pairs", "D_XY"]);
    let e = err_line(&out);
    let all = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("D_XY") && all.contains("possible values: D_DE, D_EF, D_FD"),
        "{all}"
    );

    // A preset without [train], and one with a bad field: one line each, naming it.
    let bare = tmp.path().join("bare.toml");
    let refused = |preset: &str| {
        std::fs::write(
            &bare,
            format!("seed = 1\n[grasp]\nepisodes_per_indentor = 1\n{preset}"),
        )
        .unwrap();
        err_line(
            &Command::new(exe())
                .args(["train", "--config", bare.to_str().unwrap()])
                .args([
                    "--dataset",
                    pair_dataset().to_str().unwrap(),
                    "--out",
                    "unused",
                ])
                .output()
                .unwrap(),
        )
    };
    let e = refused("");
    assert!(e.contains("section [train] is missing"), "{e}");
    let e = refused(&TRAIN.replace("daimon_resolution = 28", "daimon_resolution = 30"));
    assert!(e.contains("daimon_resolution"), "{e}");
    let e = refused(&TRAIN.replace("daimon_stem = 8", "daimon_stme = 8"));
    assert!(e.contains("daimon_stme"), "{e}");

    let latents = tmp.path().join("latents.safetensors");
    let out = ok(&Command::new(exe())
        .args(["encode", "--checkpoint", run.to_str().unwrap()])
        .args(["--dataset", pair_dataset().to_str().unwrap()])
        .args(["--out", latents.to_str().unwrap()])
        .output()
        .unwrap());
    assert!(out.contains("encoded"), "{out}");
    // The same run and dataset give the same bytes.
    let again = tmp.path().join("again.safetensors");
    ok(&Command::new(exe())
        .args(["encode", "--checkpoint", run.to_str().unwrap()])
        .args(["--dataset", pair_dataset().to_str().unwrap()])
        .args(["--out", again.to_str().unwrap()])
        .output()
        .unwrap());
    assert_eq!(
        std::fs::read(&latents).unwrap(),
        std::fs::read(&again).unwrap()
    );
    let ds = tactx::dataset::manifest::Dataset::open(pair_dataset()).unwrap();
    let rows: usize = ds
        .manifest
        .trajectories
        .iter()
        .map(|t| 2 * t.time.len())
        .sum();
    let script = format!(
        "import json\nfrom safetensors import safe_open\nfrom safetensors.numpy import load_file\n\
         t = load_file({p:?})\nmeta = json.loads(safe_open({p:?}, 'np').metadata()['tactx'])\n\
         assert t['mu'].shape == ({rows}, 16), t['mu'].shape\n\
         for k in ['sensor', 'side', 'pair', 'trajectory', 'frame', 'object', 'split', 'contact']:\n    assert t[k].shape == ({rows},), k\n\
         assert set(t['sensor'].tolist()) == {{0, 1, 2}}\n\
         assert meta['format'] == 'tactx-latents/1'\n\
         assert meta['codes']['sensor'] == ['daimon', 'eflesh', 'flexitac']\n\
         names = meta['objects']\n\
         assert 'small_ball' in names, names\n\
         print('ok', t['mu'].shape)\n",
        p = latents.to_str().unwrap()
    );
    let py = Command::new("python3")
        .args(["-c", &script])
        .output()
        .unwrap();
    assert!(
        py.status.success(),
        "{}",
        String::from_utf8_lossy(&py.stderr)
    );
}
