//! Pairwise joint training (the paper's Section 3, "Pairwise joint training").
//!
//! Each step draws one batch from every selected pair dataset, sums their losses and takes
//! one Adam step, so every encoder sees paired supervision every step.
//!
//! This is a custom loop over burn's autodiff and optimizer (`GradientsParams::from_grads`,
//! `ModuleOptimizer::step`), not burn-train's `Learner`, for three reasons: a `TrainStep`
//! receives one item and not the epoch, while alpha(t) and beta(t) are functions of the
//! epoch; the step needs three batches from three datasets of different sizes; and
//! checkpoints must be safetensors with the normalization beside them and must resume to
//! the bit-identical result of an uninterrupted run. For the same last reason batches are
//! assembled here rather than by burn's `DataLoader` (whose shuffling draws from its own
//! generator): every random draw (batch order, the reparameterization noise) is derived from
//! (seed, epoch, step), so an epoch boundary is a complete state: model, Adam moments, epoch
//! number.

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use burn::module::Module;
use burn::optim::decay::WeightDecayConfig;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use sensor_models::SensorKind;
use serde::{Deserialize, Serialize};

use super::batches::{epoch_batches, host_batches};
use super::checkpoint;
use super::data::{FrameRef, Normalization, TrainData, read_normalization};
use super::diagnose::{Diagnoser, LatentDiagnostics};
use super::loss::{self, LossConfig, Objective, PairTerms, Weights};
use super::model::{Posterior, TactxModel};
pub use super::progress::epoch_line;
#[cfg(feature = "rerun")]
pub use super::progress::record_losses;
use super::{Backend, TrainConfig, read_json, write_json};
use crate::dataset::manifest::Split;
use crate::dataset::pairing::PairDataset;

/// The files of a training run folder.
#[derive(Debug, Clone)]
pub struct RunDir(pub PathBuf);

impl RunDir {
    /// `run.json`: the training config, the dataset it read, the preset's hash.
    pub fn run_json(&self) -> PathBuf {
        self.0.join("run.json")
    }
    /// `normalization.json`.
    pub fn normalization(&self) -> PathBuf {
        self.0.join("normalization.json")
    }
    /// `metrics.jsonl`: one line per epoch.
    pub fn metrics(&self) -> PathBuf {
        self.0.join("metrics.jsonl")
    }
    /// `checkpoints/`.
    pub fn checkpoints(&self) -> PathBuf {
        self.0.join("checkpoints")
    }
    /// The final whole model.
    pub fn model(&self) -> PathBuf {
        self.0.join("model.safetensors")
    }
    /// The final encoder of one sensor.
    pub fn encoder(&self, kind: SensorKind) -> PathBuf {
        self.0
            .join("encoders")
            .join(format!("{}.safetensors", kind.name()))
    }
    /// The rerun recording of the losses.
    pub fn recording(&self) -> PathBuf {
        self.0.join("train.rrd")
    }
}

/// What `run.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunInfo {
    /// The training config as run.
    pub train: TrainConfig,
    /// Its seed, resolved.
    pub seed: u64,
    /// The dataset folder.
    pub dataset: PathBuf,
    /// SHA-256 of the preset that generated the dataset.
    pub dataset_config_sha256: String,
    /// The backend.
    pub backend: Backend,
}

/// One checkpoint's `state.json`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CheckpointState {
    /// Epochs completed.
    epochs_done: usize,
}

/// Averages of every term over an epoch, for one pair dataset or summed over all.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct TermMeans {
    /// Self-reconstruction (absent for contrastive-only).
    pub recon_self: Option<f64>,
    /// Cross-reconstruction (absent for contrastive-only).
    pub recon_cross: Option<f64>,
    /// Alignment term (NT-Xent, or the L2 pull).
    pub align: f64,
    /// KL term.
    pub kl: f64,
    /// Weighted total.
    pub total: f64,
    /// Mean positive-pair cosine of the posterior means.
    pub cosine: f64,
}

/// One line of `metrics.jsonl`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpochMetrics {
    /// 0-based epoch.
    pub epoch: usize,
    /// The weights of this epoch.
    pub weights: Weights,
    /// Training terms per selected pair dataset (as JSON, keyed `D_DE`, ...).
    pub train: BTreeMap<PairDataset, TermMeans>,
    /// Validation terms per pair dataset, with z = mu (the inference latent).
    pub val: BTreeMap<PairDataset, TermMeans>,
    /// Sum of the training totals over pair datasets (the optimized objective).
    pub train_total: f64,
    /// Sum of the validation totals.
    pub val_total: f64,
    /// Steps taken this epoch.
    pub steps: usize,
    /// Wall time of the epoch (s).
    pub seconds: f64,
    /// Whether the latent carries the contact: per-sensor KL, active units, |mu| and
    /// self-reconstruction against the training-mean predictor (absent in runs written
    /// before these diagnostics existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub latent: Option<LatentDiagnostics>,
}

/// Options of one `tactx train` run.
#[derive(Debug, Clone)]
pub struct TrainOptions {
    /// Continue from the run folder's last checkpoint.
    pub resume: bool,
    /// Stop after this many epochs in total (an interruption, for tests); `None` runs them all.
    pub stop_after: Option<usize>,
    /// The backend.
    pub backend: Backend,
    /// Progress bar and per-epoch lines on the terminal.
    pub progress: bool,
}

/// The loss terms of one batch of one pair dataset. `eps` is the reparameterization noise
/// (z = mu + sigma eps) for the two sensors; `None` decodes the means (z = mu).
pub fn pair_terms(
    model: &TactxModel,
    pair: PairDataset,
    x: [Tensor<4>; 2],
    eps: Option<[Tensor<2>; 2]>,
    loss: &LossConfig,
) -> PairTerms {
    let [ki, kj] = pair.sensors();
    let [xi, xj] = x;
    let (bi, bj) = (model.branch(ki), model.branch(kj));
    let pi = bi.encoder.forward(xi.clone());
    let pj = bj.encoder.forward(xj.clone());
    let sample = |p: &Posterior, e: Option<Tensor<2>>| match e {
        Some(e) => p.mu.clone() + p.log_var.clone().mul_scalar(0.5).exp() * e,
        None => p.mu.clone(),
    };
    let (recon_self, recon_cross) = if loss.reconstructs() {
        let [ei, ej] = match eps {
            Some([a, b]) => [Some(a), Some(b)],
            None => [None, None],
        };
        let zi = sample(&pi, ei);
        let zj = sample(&pj, ej);
        let n = zi.dims()[0];
        // Each decoder decodes both latents in one batch: [its own; the paired one].
        let both = Tensor::cat(vec![zi, zj], 0);
        let gi = bi.decoder.forward(both.clone());
        let gj = bj.decoder.forward(both);
        let half = |t: Tensor<4>, k: usize| {
            let [_, c, h, w] = t.dims();
            t.slice([k * n..(k + 1) * n, 0..c, 0..h, 0..w])
        };
        let self_ =
            loss::l1(half(gi.clone(), 0), xi.clone()) + loss::l1(half(gj.clone(), 1), xj.clone());
        let cross = loss::l1(half(gi, 1), xi) + loss::l1(half(gj, 0), xj);
        (Some(self_), Some(cross))
    } else {
        (None, None)
    };
    let align = match loss.objective {
        Objective::L2Align => loss::l2_align(pi.mu.clone(), pj.mu.clone()),
        _ => loss::nt_xent(pi.mu.clone(), pj.mu.clone(), loss.temperature),
    };
    let kl = loss::kl_term(&pi, loss.kl_reduction) + loss::kl_term(&pj, loss.kl_reduction);
    let cosine = loss::pair_cosine(pi.mu, pj.mu).mean().detach();
    PairTerms {
        recon_self,
        recon_cross,
        align,
        kl,
        cosine,
    }
}

/// One pair dataset's share of a training step.
pub struct StepBatch {
    /// Which pair dataset.
    pub pair: PairDataset,
    /// The two normalized inputs, in the pair dataset's sensor order.
    pub x: [Tensor<4>; 2],
    /// Reparameterization noise for the two sensors.
    pub eps: [Tensor<2>; 2],
}

/// One optimization step: the summed loss of every pair dataset's batch, one backward pass,
/// one Adam step. Returns the updated model and each batch's terms.
pub fn train_step(
    model: TactxModel,
    optim: &mut ModuleOptimizer,
    lr: f64,
    loss: &LossConfig,
    w: Weights,
    batches: Vec<StepBatch>,
) -> (TactxModel, Vec<PairTerms>) {
    let terms: Vec<PairTerms> = batches
        .into_iter()
        .map(|b| pair_terms(&model, b.pair, b.x, Some(b.eps), loss))
        .collect();
    let total = terms
        .iter()
        .map(|t| t.total(w))
        .reduce(|a, b| a + b)
        .expect("at least one pair dataset");
    let grads = GradientsParams::from_grads(total.backward(), &model);
    (optim.step(lr, model, grads), terms)
}

/// The optimizer of the paper: Adam (torch's epsilon 1e-8) with L2 weight decay.
pub fn optimizer(cfg: &TrainConfig) -> ModuleOptimizer {
    AdamConfig::new()
        .with_epsilon(1e-8)
        .with_weight_decay(Some(WeightDecayConfig::new(cfg.weight_decay as f32)))
        .init()
}

fn scalar(t: &Tensor<1>) -> f64 {
    t.clone().into_scalar::<f32>() as f64
}

#[derive(Default)]
struct Acc {
    n: f64,
    recon_self: f64,
    recon_cross: f64,
    align: f64,
    kl: f64,
    total: f64,
    cosine: f64,
    recon: bool,
}

impl Acc {
    fn add(&mut self, t: &PairTerms, w: Weights, weight: f64) {
        self.n += weight;
        let mut total = 0.0;
        if let (Some(s), Some(c)) = (&t.recon_self, &t.recon_cross) {
            let (s, c) = (scalar(s), scalar(c));
            self.recon = true;
            self.recon_self += weight * s;
            self.recon_cross += weight * c;
            total += w.recon * (s + c);
        }
        let (align, kl) = (scalar(&t.align), scalar(&t.kl));
        self.align += weight * align;
        self.kl += weight * kl;
        // The weighted total of the values read back, as `PairTerms::total` forms it.
        self.total += weight * (total + w.align * align + w.kl * kl);
        self.cosine += weight * scalar(&t.cosine);
    }
    fn means(&self) -> TermMeans {
        let n = self.n.max(1e-300);
        TermMeans {
            recon_self: self.recon.then(|| self.recon_self / n),
            recon_cross: self.recon.then(|| self.recon_cross / n),
            align: self.align / n,
            kl: self.kl / n,
            total: self.total / n,
            cosine: self.cosine / n,
        }
    }
}

/// Validation terms of every selected pair dataset with z = mu, in batches of `b`.
pub fn validate(
    model: &TactxModel,
    data: &TrainData,
    norm: &Normalization,
    loss: &LossConfig,
    w: Weights,
    b: usize,
    split: Split,
) -> BTreeMap<PairDataset, TermMeans> {
    let device = &model.devices()[0];
    let mut out = BTreeMap::new();
    for p in &data.pairs {
        let frames = p.split(split);
        let mut acc = Acc::default();
        for chunk in frames.chunks(b.min(frames.len())) {
            if chunk.len() < 2 {
                continue;
            }
            let x = data.batch(p.pair, chunk, norm, device);
            let t = pair_terms(model, p.pair, x, None, loss);
            acc.add(&t, w, chunk.len() as f64);
        }
        out.insert(p.pair, acc.means());
    }
    out
}

fn checkpoint_dir(run: &RunDir, epochs_done: usize) -> PathBuf {
    run.checkpoints().join(format!("epoch-{epochs_done:04}"))
}

/// The `epoch-NNNN` folders of the run, with their epoch counts, in ascending order.
fn checkpoint_epochs(run: &RunDir) -> Result<Vec<(usize, PathBuf)>> {
    numbered_dirs(&run.checkpoints(), "epoch-")
}

/// The folders `PREFIX<number>` of `dir` with their numbers, in ascending order (none if
/// `dir` does not exist): a run's checkpoints.
pub(crate) fn numbered_dirs(dir: &Path, prefix: &str) -> Result<Vec<(usize, PathBuf)>> {
    if !dir.exists() {
        return Ok(Vec::new());
    }
    let mut all = Vec::new();
    for e in std::fs::read_dir(dir).with_context(|| format!("{}: cannot list", dir.display()))? {
        let p = e?.path();
        if let Some(n) = p
            .file_name()
            .and_then(|n| n.to_str())
            .and_then(|n| n.strip_prefix(prefix))
            .and_then(|n| n.parse::<usize>().ok())
        {
            all.push((n, p));
        }
    }
    all.sort();
    Ok(all)
}

/// The latest complete checkpoint of `all` (number, folder): the highest whose `state.json`
/// (written last) exists.
pub(crate) fn last_complete(all: Vec<(usize, PathBuf)>) -> Option<(PathBuf, usize)> {
    all.into_iter()
        .rev()
        .find(|(_, p)| p.join("state.json").exists())
        .map(|(n, p)| (p, n))
}

/// The latest complete checkpoint: the `epoch-NNNN` folder with the most epochs whose
/// `state.json` (written last) exists.
fn last_checkpoint(run: &RunDir) -> Result<Option<(PathBuf, usize)>> {
    Ok(last_complete(checkpoint_epochs(run)?))
}

fn save_checkpoint(
    run: &RunDir,
    model: &TactxModel,
    optim: &ModuleOptimizer,
    cfg: &TrainConfig,
    epochs_done: usize,
) -> Result<()> {
    let dir = checkpoint_dir(run, epochs_done);
    std::fs::create_dir_all(&dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    // `valid()` folds the batch norms' last running-statistics update into their stored
    // value (burn keeps it pending until the next update), so the checkpoint holds the
    // statistics the in-memory model continues from.
    checkpoint::save_model(&model.valid(), &cfg.model, &dir.join("model.safetensors"))?;
    let opt = dir.join("optimizer.bpk");
    optim
        .save(&opt)
        .map_err(|e| anyhow::anyhow!("{}: cannot write: {e:?}", opt.display()))?;
    write_json(&dir.join("state.json"), &CheckpointState { epochs_done })?;
    // Older checkpoints beyond `keep_checkpoints`.
    let all = checkpoint_epochs(run)?;
    let drop = all.len().saturating_sub(cfg.keep_checkpoints);
    for (_, p) in &all[..drop] {
        let _ = std::fs::remove_dir_all(p);
    }
    Ok(())
}

/// The outcome of a training run.
#[derive(Debug, Clone)]
pub struct TrainSummary {
    /// Every epoch's metrics, from the first (including epochs of a resumed run's earlier
    /// part).
    pub epochs: Vec<EpochMetrics>,
    /// Whether all configured epochs are done (false after `stop_after`).
    pub finished: bool,
}

/// An untrained model of the config's architecture and seed, its parameters initialized
/// from the seed.
pub fn initial_model(cfg: &TrainConfig, seed: u64, device: &Device) -> TactxModel {
    super::seeded_init(device, seed, || cfg.model.init(device))
}

/// Trains on the dataset in `dataset_dir` into `out` (see [`RunDir`]).
pub fn train(
    cfg: &TrainConfig,
    seed: u64,
    dataset_dir: &Path,
    out: &Path,
    opts: &TrainOptions,
) -> Result<TrainSummary> {
    cfg.validate()?;
    let run = RunDir(out.to_path_buf());
    let mut data = TrainData::open(dataset_dir, &cfg.pairs, cfg.model.daimon_resolution)?;
    if let Some(n) = cfg.train_trajectories {
        data.limit_train_trajectories(n)?;
    }
    let info = RunInfo {
        train: cfg.clone(),
        seed,
        dataset: dataset_dir.to_path_buf(),
        dataset_config_sha256: data.dataset.manifest.config_sha256.clone(),
        backend: opts.backend,
    };
    let resumed = run.run_json().exists();
    if resumed {
        if !opts.resume {
            bail!(
                "{}: already holds a training run; pass --resume to continue it or choose \
                 another --out",
                out.display()
            );
        }
        let old: RunInfo = read_json(&run.run_json())?;
        if old.train != info.train || old.seed != info.seed {
            bail!(
                "{}: was started with another training config or seed; it cannot be resumed \
                 with this one",
                run.run_json().display()
            );
        }
        if old.dataset_config_sha256 != info.dataset_config_sha256 {
            bail!(
                "{}: was trained on a dataset of other settings than {} (another identity)",
                out.display(),
                dataset_dir.display()
            );
        }
    } else {
        std::fs::create_dir_all(out)
            .with_context(|| format!("{}: cannot create", out.display()))?;
        write_json(&run.run_json(), &info)?;
    }

    let device = opts.backend.device()?;
    let ad = device.clone().autodiff();
    let norm = if resumed && run.normalization().exists() {
        read_normalization(&run.normalization())?
    } else {
        let n = data.normalization(cfg.norm_frames);
        write_json(&run.normalization(), &n)?;
        n
    };

    let diagnoser = Diagnoser::new(&data, &norm, cfg.diagnostic_frames, cfg.batch_size);
    let mut optim = optimizer(cfg);
    let mut model = initial_model(cfg, seed, &ad);
    let mut history: Vec<EpochMetrics> = Vec::new();
    let mut start = 0;
    if resumed && let Some((dir, done)) = last_checkpoint(&run)? {
        let (m, _) = checkpoint::load_model(&dir.join("model.safetensors"), Some(&cfg.model), &ad)?;
        model = m;
        let opt = dir.join("optimizer.bpk");
        optim = optim
            .load(&opt)
            .map_err(|e| anyhow::anyhow!("{}: cannot read: {e:?}", opt.display()))?;
        start = done;
        if run.metrics().exists() {
            let text = std::fs::read_to_string(run.metrics())?;
            for (k, line) in text.lines().enumerate() {
                let m: EpochMetrics = serde_json::from_str(line)
                    .with_context(|| format!("{}: line {}", run.metrics().display(), k + 1))?;
                if m.epoch < done {
                    history.push(m);
                }
            }
        }
    }
    // metrics.jsonl holds exactly the epochs of the model being continued.
    {
        let mut text = String::new();
        for m in &history {
            text.push_str(&serde_json::to_string(m)?);
            text.push('\n');
        }
        crate::dataset::atomic::write(&run.metrics(), text.as_bytes())?;
    }

    let b = cfg.batch_size;
    let (sizes, full_pass) = data.step_plan(b);
    let steps = cfg.steps_per_epoch.unwrap_or(full_pass);
    let end = opts.stop_after.unwrap_or(cfg.epochs).min(cfg.epochs);
    let bar = if opts.progress {
        let bar = indicatif::ProgressBar::new(((cfg.epochs) * steps) as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] epoch {msg} ({pos}/{len} steps, eta {eta})",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar.set_position((start * steps) as u64);
        bar
    } else {
        indicatif::ProgressBar::hidden()
    };
    let mut metrics_file = std::fs::OpenOptions::new()
        .append(true)
        .open(run.metrics())
        .with_context(|| format!("{}: cannot open", run.metrics().display()))?;
    let d = cfg.model.latent_dim;
    for epoch in start..end {
        let t0 = Instant::now();
        bar.set_message(format!("{}/{}", epoch + 1, cfg.epochs));
        // The warm-ups advance once an epoch, as an epoch-indexed schedule does (the paper's
        // "warmed up over the first 30 epochs"), so epoch 0 of a warm-up trains on
        // reconstruction alone. Advancing them every step instead was tried on the ci preset
        // (seed 42): the positive-pair cosine fell from 0.78 to 0.06.
        let w = cfg.loss.weights(epoch);
        let plans: Vec<Vec<Vec<FrameRef>>> = data
            .pairs
            .iter()
            .enumerate()
            .map(|(k, p)| epoch_batches(&p.train, sizes[k], steps, seed, epoch, k))
            .collect();
        let mut accs: Vec<Acc> = data.pairs.iter().map(|_| Acc::default()).collect();
        // The next step's batches are read, normalized and drawn on a second thread while the
        // device runs this one (the same data in the same order: the result does not change).
        model = std::thread::scope(|scope| {
            let mut model = model;
            let (tx, rx) = std::sync::mpsc::sync_channel(1);
            let (plans, norm, data, sizes) = (&plans, &norm, &data, &sizes);
            scope.spawn(move || {
                for step in 0..steps {
                    if tx
                        .send(host_batches(data, plans, norm, sizes, d, seed, epoch, step))
                        .is_err()
                    {
                        break;
                    }
                }
            });
            for host in rx.iter().take(steps) {
                let batches: Vec<StepBatch> = host.into_iter().map(|h| h.on(&ad)).collect();
                let terms;
                (model, terms) =
                    train_step(model, &mut optim, cfg.learning_rate, &cfg.loss, w, batches);
                for (k, t) in terms.iter().enumerate() {
                    accs[k].add(t, w, 1.0);
                }
                bar.inc(1);
            }
            model
        });
        let train: BTreeMap<PairDataset, TermMeans> = data
            .pairs
            .iter()
            .zip(&accs)
            .map(|(p, a)| (p.pair, a.means()))
            .collect();
        let inference = model.valid();
        let val = validate(&inference, &data, &norm, &cfg.loss, w, b, Split::Val);
        let decode = cfg.loss.reconstructs();
        let latent = LatentDiagnostics {
            train: diagnoser.diagnose(&inference, &data, &norm, Split::Train, decode),
            val: diagnoser.diagnose(&inference, &data, &norm, Split::Val, decode),
        };
        let m = EpochMetrics {
            epoch,
            weights: w,
            train_total: train.values().map(|t| t.total).sum(),
            val_total: val.values().map(|t| t.total).sum(),
            train,
            val,
            steps,
            seconds: t0.elapsed().as_secs_f64(),
            latent: Some(latent),
        };
        writeln!(metrics_file, "{}", serde_json::to_string(&m)?)?;
        metrics_file.flush()?;
        if opts.progress {
            bar.println(epoch_line(&m));
        }
        history.push(m);
        let done = epoch + 1;
        if done % cfg.checkpoint_every == 0 || done == cfg.epochs || done == end {
            save_checkpoint(&run, &model, &optim, cfg, done)?;
        }
    }
    bar.finish_and_clear();
    let finished = end == cfg.epochs;
    if finished {
        let model = model.valid();
        checkpoint::save_model(&model, &cfg.model, &run.model())?;
        let run_json = std::fs::read(run.run_json())
            .with_context(|| format!("{}: cannot read", run.run_json().display()))?;
        let space = checkpoint::latent_space_id(&run_json);
        for kind in SensorKind::ALL {
            let path = run.encoder(kind);
            checkpoint::save_encoder(&model, kind, &cfg.model, &norm, &space, &path)?;
        }
        #[cfg(feature = "rerun")]
        record_losses(&history, &run.recording())?;
    }
    Ok(TrainSummary {
        epochs: history,
        finished,
    })
}

#[cfg(test)]
mod tests {
    use super::super::batches::{noise, rng};
    use super::*;
    use crate::train::checkpoint::tests::tiny;

    fn frames(n: usize) -> Vec<FrameRef> {
        (0..n)
            .map(|k| FrameRef {
                trajectory: k / 7,
                frame: k % 7,
            })
            .collect()
    }

    #[test]
    fn an_epochs_batches_are_whole_permutations_fixed_by_seed_epoch_and_pair() {
        let all = frames(50);
        let b = epoch_batches(&all, 16, 6, 42, 3, 1);
        assert_eq!(b.len(), 6);
        // Permutations of 50 cut into batches of 16: 3 per permutation, the tail of 2 dropped.
        for perm in b.chunks(3) {
            let mut seen: Vec<FrameRef> = perm.iter().flatten().copied().collect();
            assert_eq!(seen.len(), 48);
            seen.sort_by_key(|f| (f.trajectory, f.frame));
            seen.dedup();
            assert_eq!(seen.len(), 48, "a frame twice in one permutation");
        }
        assert_eq!(b, epoch_batches(&all, 16, 6, 42, 3, 1));
        assert_ne!(b, epoch_batches(&all, 16, 6, 42, 4, 1));
        assert_ne!(b, epoch_batches(&all, 16, 6, 42, 3, 2));
        assert_ne!(b, epoch_batches(&all, 16, 6, 43, 3, 1));
    }

    #[test]
    fn the_noise_streams_of_steps_and_pairs_are_distinct() {
        use rand::Rng;
        let first = |epoch, step, stream| rng(7, epoch, step, stream).random::<u64>();
        let draws = [
            first(0, 1, 0),
            first(0, 2, 0),
            first(1, 1, 0),
            first(0, 1, 1),
        ];
        for i in 0..draws.len() {
            for j in i + 1..draws.len() {
                assert_ne!(draws[i], draws[j]);
            }
        }
    }

    /// A tiny model overfits one fixed batch of each pair dataset: every term the step
    /// optimizes falls, which the loop's bookkeeping (gradients of the summed loss, Adam,
    /// the model handed back) must allow.
    #[test]
    fn training_steps_on_a_fixed_batch_lower_the_objective() {
        let device = Device::flex().autodiff();
        let cfg = TrainConfig {
            model: tiny(),
            ..toml::from_str("epochs = 1\nlearning_rate = 3e-3").unwrap()
        };
        let mut model = initial_model(&cfg, 1, &device);
        let mut optim = optimizer(&cfg);
        let w = cfg.loss.weights(100);
        let n = 8;
        let input = |kind: SensorKind, salt: usize| -> Tensor<4> {
            let shape = cfg.model.input_shape(kind);
            let len: usize = shape.iter().product();
            let v: Vec<f32> = (0..n * len)
                .map(|i| (((i * 31 + salt * 7) % 17) as f32 - 8.0) / 8.0)
                .collect();
            let mut dims = [n, 1, 1, 1];
            for (d, s) in dims[1..].iter_mut().zip(shape.iter().chain([1, 1].iter())) {
                *d = *s;
            }
            Tensor::from_data(TensorData::new(v, dims), &device)
        };
        let mut r = rng(1, 0, 1, 0);
        let eps: Vec<[Tensor<2>; 2]> = (0..3)
            .map(|_| {
                [0, 1].map(|_| Tensor::from_data(noise(&mut r, n, cfg.model.latent_dim), &device))
            })
            .collect();
        let batches = || -> Vec<StepBatch> {
            PairDataset::ALL
                .iter()
                .enumerate()
                .map(|(k, &pair)| {
                    let [a, b] = pair.sensors();
                    StepBatch {
                        pair,
                        x: [input(a, k), input(b, k + 1)],
                        eps: eps[k].clone(),
                    }
                })
                .collect()
        };
        let total = |t: &[PairTerms]| t.iter().map(|t| scalar(&t.total(w))).sum::<f64>();
        let mut first = None;
        let mut last = 0.0;
        for _ in 0..30 {
            let terms;
            (model, terms) = train_step(
                model,
                &mut optim,
                cfg.learning_rate,
                &cfg.loss,
                w,
                batches(),
            );
            last = total(&terms);
            first.get_or_insert(last);
        }
        let first = first.unwrap();
        assert!(last.is_finite() && last < 0.7 * first, "{first} -> {last}");
    }
}
