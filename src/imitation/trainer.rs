//! `tactx policy train`: ACT on one task's demonstrations seen through one sensor, with the
//! paper's optimizer (AdamW, weight decay 1e-4, gradient norm clipped at 10, lr 1e-5 and
//! 1e-4 for a raw-Daimon tactile backbone), resumable from its checkpoints.
//!
//! Every random draw of step `s` comes from (seed, s): the batch's episodes and start steps
//! and the CVAE's reparameterization noise from a `ChaCha8Rng` of [`step_seed`], dropout
//! from burn's device generator reseeded with it (under [`crate::train::seeded`]'s lock: the
//! generator is global to the process). So a run
//! resumed from a checkpoint (weights, AdamW moments, step count) continues exactly as the
//! uninterrupted run would.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use act::{Act, ActInput, ActTarget, act_loss};
use anyhow::{Context, Result, bail};
use burn::module::{Module, ModuleVisitor, Param, ParamId};
use burn::optim::grad_clipping::GradientClippingConfig;
use burn::optim::lr_scheduler::module_lr_scheduler::{ModuleLearningRate, ModuleLrScheduler};
use burn::optim::{AdamWConfig, GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use sensor_models::SensorKind;
use serde::{Deserialize, Serialize};

use super::checkpoint::{PolicyMeta, save_policy};
use super::contact::ContactDetector;
use super::data::{Tactile, TrainingSet};
use super::variant::{Variant, contact_signal};
use super::{act_config, to_tensors};
use crate::config::{Experiment, PolicyConfig};
use crate::train::checkpoint::DeployedEncoder;
use crate::train::trainer::RunDir;
use crate::train::{Backend, read_json, write_json};

/// The files of a policy run folder.
#[derive(Debug, Clone)]
pub struct PolicyRun(pub PathBuf);

impl PolicyRun {
    /// `run.json`: what the run was started with.
    pub fn run_json(&self) -> PathBuf {
        self.0.join("run.json")
    }
    /// `metrics.jsonl`: one line per logged step.
    pub fn metrics(&self) -> PathBuf {
        self.0.join("metrics.jsonl")
    }
    /// The finished policy.
    pub fn policy(&self) -> PathBuf {
        self.0.join("policy.safetensors")
    }
    /// `checkpoints/step-NNNNNN/`.
    pub fn checkpoint(&self, step: usize) -> PathBuf {
        self.0.join("checkpoints").join(format!("step-{step:06}"))
    }
    /// The loss curves for rerun.
    pub fn recording(&self) -> PathBuf {
        self.0.join("losses.rrd")
    }
}

/// What a policy run was started with (`run.json`); a resumed run must match it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolicyRunInfo {
    /// `[policy]` as run.
    pub policy: PolicyConfig,
    /// The variant.
    pub variant: Variant,
    /// The sensor of the demonstrations.
    pub sensor: SensorKind,
    /// The demonstrations folder.
    pub demos: PathBuf,
    /// SHA-256 of the preset that wrote them.
    pub demos_config_sha256: String,
    /// The TactX run whose encoders a TactX policy reads.
    pub tactx_run: Option<PathBuf>,
    /// The seed of every draw.
    pub seed: u64,
    /// The backend.
    pub backend: Backend,
}

/// One line of `metrics.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StepMetrics {
    /// Steps done.
    pub step: usize,
    /// L1 over valid action steps (normalized units), mean over the logged steps.
    pub l1: f64,
    /// KL of the CVAE posterior, mean over the logged steps.
    pub kl: f64,
    /// l1 + lambda_KL kl.
    pub total: f64,
    /// Global gradient norm before clipping, mean over the logged steps.
    pub grad_norm: f64,
    /// Wall time since the (resumed) start (s).
    pub seconds: f64,
}

/// Options of `tactx policy train`.
#[derive(Debug, Clone)]
pub struct PolicyTrainOptions {
    /// The TactX run (its `encoders/`) a TactX policy reads.
    pub tactx_run: Option<PathBuf>,
    /// The seed (default: the demonstrations' preset seed).
    pub seed: Option<u64>,
    /// Continue from the last checkpoint.
    pub resume: bool,
    /// Stop after this many steps in total (an interruption, for tests).
    pub stop_after: Option<usize>,
    /// The backend.
    pub backend: Backend,
    /// Progress bar.
    pub progress: bool,
}

/// The seed of step `step`'s draws.
pub fn step_seed(seed: u64, step: usize) -> u64 {
    sim::splitmix64(sim::splitmix64(seed ^ 0x0ac7_0000_0000_0000) ^ step as u64)
}

/// The tactile input of a policy of `variant` trained on `sensor`, fitted on (or read for)
/// the training demonstrations.
pub fn training_tactile(
    variant: Variant,
    sensor: SensorKind,
    cfg: &PolicyConfig,
    demos: &Path,
    tactx_run: Option<&Path>,
    daimon: &sensor_models::daimon::DaimonParams,
    device: &Device,
) -> Result<(Tactile, Vec<ContactDetector>)> {
    Ok(match variant {
        Variant::Vision => (Tactile::None, Vec::new()),
        Variant::Raw if sensor == SensorKind::Daimon => (
            Tactile::Composite {
                params: daimon.clone(),
                size: cfg.daimon_composite,
            },
            Vec::new(),
        ),
        Variant::Raw => (Tactile::Raw(sensor), Vec::new()),
        Variant::Tactx => {
            let run = tactx_run.context(
                "a TactX policy reads a TactX run's encoders: give --tactx-run (a `tactx train` \
                 output folder)",
            )?;
            let path = RunDir(run.to_path_buf()).encoder(sensor);
            let e = DeployedEncoder::load(&path, sensor, device)?;
            if e.latent_space.is_none() {
                bail!(
                    "{}: carries no latent-space identity (written before encoders had one); \
                     retrain the TactX run",
                    path.display()
                );
            }
            (Tactile::Latent(Box::new(e)), Vec::new())
        }
        Variant::Contact => {
            let all = fit_contact(demos, cfg.include_failed)?;
            let d = all
                .iter()
                .find(|d| d.sensor == sensor)
                .cloned()
                .with_context(|| format!("{}: not observed through {sensor}", demos.display()))?;
            (Tactile::Contact(d), all)
        }
    })
}

/// Every sensor's contact detector, fitted on the training episodes of `dir` only (both
/// fingers' frames pooled, labelled by the simulation's `contact` column).
pub fn fit_contact(dir: &Path, include_failed: bool) -> Result<Vec<ContactDetector>> {
    let demos = dataset::episodes::Demos::open(dir)?;
    let mut files = Vec::new();
    for (k, e) in demos.manifest.episodes.iter().enumerate() {
        if e.success || include_failed {
            files.push(demos.episode(k)?);
        }
    }
    let mut out = Vec::new();
    for &kind in &demos.manifest.sensors {
        let frames = || {
            files.iter().flat_map(move |f| {
                let labels = f.contact();
                (0..f.steps).flat_map(move |t| {
                    let labels = labels[t];
                    (0..2).map(move |s| (contact_signal(&f.observation(kind, s, t)), labels[s]))
                })
            })
        };
        out.push(
            ContactDetector::fit(kind, frames)
                .with_context(|| format!("{}: the {} contact detector", dir.display(), kind))?,
        );
    }
    Ok(out)
}

/// Scales `grads` so their global L2 norm is at most `max_norm` (as PyTorch's
/// `clip_grad_norm_`; burn's own clipping is per parameter tensor) and returns the norm
/// before clipping.
pub fn clip_global_norm(grads: &mut GradientsParams, model: &Act, max_norm: f64) -> f64 {
    struct Ids(Vec<(ParamId, usize)>);
    impl ModuleVisitor for Ids {
        fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
            self.0.push((p.id, D));
        }
    }
    let mut ids = Ids(Vec::new());
    model.visit(&mut ids);
    fn sq<const D: usize>(g: &GradientsParams, id: ParamId) -> f64 {
        g.get::<D>(id)
            .map(|t| t.square().sum().into_scalar::<f32>() as f64)
            .unwrap_or(0.0)
    }
    fn scale<const D: usize>(g: &mut GradientsParams, id: ParamId, c: f64) {
        if let Some(t) = g.remove::<D>(id) {
            g.register::<D>(id, t.mul_scalar(c));
        }
    }
    let mut total = 0.0;
    for &(id, d) in &ids.0 {
        total += match d {
            1 => sq::<1>(grads, id),
            2 => sq::<2>(grads, id),
            3 => sq::<3>(grads, id),
            4 => sq::<4>(grads, id),
            _ => panic!("a rank-{d} parameter"),
        };
    }
    let norm = total.sqrt();
    let c = max_norm / (norm + 1e-6);
    if c < 1.0 {
        for &(id, d) in &ids.0 {
            match d {
                1 => scale::<1>(grads, id, c),
                2 => scale::<2>(grads, id, c),
                3 => scale::<3>(grads, id, c),
                _ => scale::<4>(grads, id, c),
            }
        }
    }
    norm
}

/// The outcome of a run.
#[derive(Debug, Clone)]
pub struct PolicySummary {
    /// Every logged step, from the first.
    pub metrics: Vec<StepMetrics>,
    /// Whether all configured steps are done (the policy file written).
    pub finished: bool,
}

/// Trains a policy of `variant` on the demonstrations `demos` seen through `sensor` into
/// the run folder `out`.
pub fn train_policy(
    cfg: &PolicyConfig,
    demos: &Path,
    variant: Variant,
    sensor: SensorKind,
    out: &Path,
    opts: &PolicyTrainOptions,
    daimon: &sensor_models::daimon::DaimonParams,
) -> Result<PolicySummary> {
    cfg.validate()?;
    let manifest = dataset::episodes::DemoManifest::read(demos)?;
    let preset = Experiment::from_text(&manifest.config, &demos.join("demos.json"))?;
    let seed = opts.seed.unwrap_or(preset.seed);
    let run = PolicyRun(out.to_path_buf());
    let info = PolicyRunInfo {
        policy: cfg.clone(),
        variant,
        sensor,
        demos: demos.to_path_buf(),
        demos_config_sha256: manifest.config_sha256.clone(),
        tactx_run: opts.tactx_run.clone(),
        seed,
        backend: opts.backend,
    };
    let resumed = run.run_json().exists();
    if resumed {
        if !opts.resume {
            bail!(
                "{}: already holds a policy run; pass --resume to continue it or choose another \
                 --out",
                out.display()
            );
        }
        let old: PolicyRunInfo = read_json(&run.run_json())?;
        if old != info {
            bail!(
                "{}: was started with another config, variant, sensor, demonstrations or seed; \
                 it cannot be resumed with these",
                run.run_json().display()
            );
        }
    }
    let device = opts.backend.device()?;
    let ad = device.clone().autodiff();
    let (tactile, contact) = training_tactile(
        variant,
        sensor,
        cfg,
        demos,
        opts.tactx_run.as_deref(),
        daimon,
        &device,
    )?;
    let set = TrainingSet::open(demos, &tactile, cfg.include_failed, cfg.std_floor)?;
    // The TactX latent's width; only a TactX policy reads it.
    let latent_dim = match &tactile {
        Tactile::Latent(e) => e.config.latent_dim,
        _ => 0,
    };
    let acfg = act_config(&cfg.model, variant, sensor, set.cameras.len(), latent_dim);
    acfg.validate()
        .map_err(|e| anyhow::anyhow!("[policy.model]: {e}"))?;
    if !resumed {
        std::fs::create_dir_all(out)
            .with_context(|| format!("{}: cannot create", out.display()))?;
        write_json(&run.run_json(), &info)?;
    }
    let meta = |steps: usize| PolicyMeta {
        variant,
        sensor,
        task: manifest.task.clone(),
        act: acfg.clone(),
        norm: set.norm.clone(),
        daimon_composite: cfg.daimon_composite,
        latent_space: match &tactile {
            Tactile::Latent(e) => e.latent_space.clone(),
            _ => None,
        },
        tactx_run: opts.tactx_run.clone(),
        contact: contact.clone(),
        preset: manifest.config.clone(),
        preset_sha256: manifest.config_sha256.clone(),
        steps,
    };

    let mut model = crate::train::seeded_init(&ad, seed, || acfg.init(&ad));
    if let Some(p) = &cfg.camera_backbone_init {
        model
            .camera_backbone
            .load_torchvision(p)
            .map_err(|e| anyhow::anyhow!("policy.camera_backbone_init: {e}"))?;
    }
    let mut optim: ModuleOptimizer = AdamWConfig::new()
        .with_weight_decay(cfg.weight_decay as f32)
        .with_grad_clipping(None::<GradientClippingConfig>)
        .init();
    let mut lr = ModuleLrScheduler::new(cfg.learning_rate);
    if let Some(g) = model.tactile_backbone_group() {
        lr = lr.with_group(g, cfg.tactile_backbone_learning_rate);
    }
    let mut start = 0;
    let mut history: Vec<StepMetrics> = Vec::new();
    if resumed && let Some((dir, done)) = last_checkpoint(&run)? {
        crate::train::checkpoint::load(&mut model, &dir.join("policy.safetensors"))?;
        let opt = dir.join("optimizer.bpk");
        optim = optim
            .load(&opt)
            .map_err(|e| anyhow::anyhow!("{}: cannot read: {e:?}", opt.display()))?;
        start = done;
        if run.metrics().exists() {
            for (k, line) in std::fs::read_to_string(run.metrics())?.lines().enumerate() {
                let m: StepMetrics = serde_json::from_str(line)
                    .with_context(|| format!("{}: line {}", run.metrics().display(), k + 1))?;
                if m.step <= done {
                    history.push(m);
                }
            }
        }
    }
    let mut text = String::new();
    for m in &history {
        text.push_str(&serde_json::to_string(m)?);
        text.push('\n');
    }
    crate::dataset::atomic::write(&run.metrics(), text.as_bytes())?;
    let mut metrics_file = std::fs::OpenOptions::new()
        .append(true)
        .open(run.metrics())
        .with_context(|| format!("{}: cannot open", run.metrics().display()))?;

    let (_, ch, cw) = set.cameras[0].clone();
    let end = opts.stop_after.unwrap_or(cfg.steps).min(cfg.steps);
    let log_every = (cfg.steps / 100).clamp(1, 200);
    let kl_weight = variant.kl_weight(cfg);
    let bar = if opts.progress {
        let bar = indicatif::ProgressBar::new(cfg.steps as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} steps, {msg} (eta {eta})",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar
    } else {
        indicatif::ProgressBar::hidden()
    };
    bar.set_position(start as u64);
    let t0 = Instant::now();
    let mut acc = [0.0f64; 4];
    let mut n_acc = 0usize;
    for step in start..end {
        let s = step_seed(seed, step);
        let mut rng = ChaCha8Rng::seed_from_u64(s);
        let batch = set.sample(&mut rng, cfg.batch_size, acfg.chunk, &tactile);
        let eps: Vec<f32> = (0..batch.len * acfg.latent_dim)
            .map(|_| StandardNormal.sample(&mut rng))
            .collect();
        let eps = Tensor::<2>::from_data(TensorData::new(eps, [batch.len, acfg.latent_dim]), &ad);
        let (input, target) = to_tensors(&batch, &acfg, [ch, cw], cfg.daimon_composite, &ad);
        let step_in = StepInput {
            input,
            target,
            eps,
            seed: s,
            kl_weight,
            clip: cfg.grad_clip_norm,
        };
        let vals;
        (model, vals) = train_step(model, &mut optim, lr.step(), step_in);
        if !vals.iter().all(|v| v.is_finite()) {
            bail!("step {step}: the loss is not finite ({vals:?}); lower policy.learning_rate");
        }
        for (a, v) in acc.iter_mut().zip(vals) {
            *a += v;
        }
        n_acc += 1;
        let done = step + 1;
        bar.inc(1);
        if done % log_every == 0 || done == end {
            let k = n_acc as f64;
            let m = StepMetrics {
                step: done,
                l1: acc[0] / k,
                kl: acc[1] / k,
                total: acc[2] / k,
                grad_norm: acc[3] / k,
                seconds: t0.elapsed().as_secs_f64(),
            };
            bar.set_message(format!("L1 {:.4} KL {:.3}", m.l1, m.kl));
            writeln!(metrics_file, "{}", serde_json::to_string(&m)?)?;
            history.push(m);
            (acc, n_acc) = ([0.0; 4], 0);
        }
        if done % cfg.checkpoint_every == 0 || done == end {
            save_checkpoint(&run, &model, &optim, &meta(done), done)?;
        }
    }
    bar.finish_and_clear();
    let finished = end == cfg.steps;
    if finished {
        save_policy(&model.valid(), &meta(cfg.steps), &run.policy())?;
        #[cfg(feature = "rerun")]
        record_losses(&history, &run.recording())?;
    }
    Ok(PolicySummary {
        metrics: history,
        finished,
    })
}

/// One training step's input.
pub struct StepInput {
    /// The observations.
    pub input: ActInput,
    /// The demonstrated chunk.
    pub target: ActTarget,
    /// The reparameterization noise, [batch, latent].
    pub eps: Tensor<2>,
    /// The seed of the step's dropout draws.
    pub seed: u64,
    /// lambda_KL.
    pub kl_weight: f64,
    /// Global gradient norm bound.
    pub clip: f64,
}

/// One AdamW step: forward with the CVAE posterior, L1 + lambda_KL KL, backward, the gradient
/// clipped by global norm, the update. Returns the model and (L1, KL, total, gradient norm
/// before clipping).
pub fn train_step(
    model: Act,
    optim: &mut ModuleOptimizer,
    lr: ModuleLearningRate,
    s: StepInput,
) -> (Act, [f64; 4]) {
    let device = s.eps.device();
    // Dropout draws from the device's generator, reseeded for the step.
    let out = crate::train::seeded(&device, s.seed, || {
        model.forward_with_noise(s.input, Some(&s.target), Some(s.eps))
    });
    let losses = act_loss(&out, &s.target, s.kl_weight);
    let vals = [
        scalar(&losses.l1),
        scalar(&losses.kl),
        scalar(&losses.total),
    ];
    let mut grads = GradientsParams::from_grads(losses.total.backward(), &model);
    let norm = clip_global_norm(&mut grads, &model, s.clip);
    let model = optim.step(lr, model, grads);
    (model, [vals[0], vals[1], vals[2], norm])
}

fn scalar(t: &Tensor<1>) -> f64 {
    t.clone().into_scalar::<f32>() as f64
}

fn save_checkpoint(
    run: &PolicyRun,
    model: &Act,
    optim: &ModuleOptimizer,
    meta: &PolicyMeta,
    step: usize,
) -> Result<()> {
    let dir = run.checkpoint(step);
    std::fs::create_dir_all(&dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    // `valid()` folds the batch norms' pending running-statistics update into their stored
    // value (burn applies it only at the next update), so the checkpoint holds what the
    // in-memory model continues from.
    save_policy(&model.valid(), meta, &dir.join("policy.safetensors"))?;
    let opt = dir.join("optimizer.bpk");
    optim
        .save(&opt)
        .map_err(|e| anyhow::anyhow!("{}: cannot write: {e:?}", opt.display()))?;
    write_json(&dir.join("state.json"), &step)?;
    // Keep the two latest.
    let all = checkpoints(run)?;
    for (_, p) in &all[..all.len().saturating_sub(2)] {
        let _ = std::fs::remove_dir_all(p);
    }
    Ok(())
}

fn checkpoints(run: &PolicyRun) -> Result<Vec<(usize, PathBuf)>> {
    crate::train::trainer::numbered_dirs(&run.0.join("checkpoints"), "step-")
}

/// The latest complete checkpoint (its `state.json`, written last, exists).
fn last_checkpoint(run: &PolicyRun) -> Result<Option<(PathBuf, usize)>> {
    Ok(crate::train::trainer::last_complete(checkpoints(run)?))
}

/// The loss curves as rerun scalars.
#[cfg(feature = "rerun")]
pub fn record_losses(history: &[StepMetrics], path: &Path) -> Result<()> {
    let (rec, tmp) = crate::recording::create("tactx_policy_train", path)?;
    for m in history {
        rec.set_time_sequence("step", m.step as i64);
        rec.log("loss/l1", &rerun::Scalars::single(m.l1))?;
        rec.log("loss/kl", &rerun::Scalars::single(m.kl))?;
        rec.log("loss/total", &rerun::Scalars::single(m.total))?;
        rec.log("grad_norm", &rerun::Scalars::single(m.grad_norm))?;
    }
    crate::recording::finish(rec, tmp, path)
}
