//! One TactX training step (a batch from each of D_DE, D_EF and D_FD, forward, backward, Adam)
//! at the shapes of the `ci` and `paper` presets, on burn's flex CPU backend.
//!
//! `cargo bench --bench train`. TACTX_BENCH_PAPER=0 skips the paper shapes, whose step takes
//! tens of seconds on a CPU; TACTX_BENCH_PAPER=steps:3 times them as the median of 3 steps.
//! TACTX_BENCH_BACKEND=libtorch runs burn's LibTorch backend, in a build with `--features
//! libtorch` (docs/speed.md). Throughput is reported as training pairs per second (three pair
//! datasets x batch size per step).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};

use burn::optim::ModuleOptimizer;
use burn::prelude::*;
use tactx::config::train::Weights;
use tactx::dataset::pairing::PairDataset;
use tactx::experiment::Experiment;
use tactx::train::model::TactxModel;
use tactx::train::trainer::{StepBatch, initial_model, optimizer, train_step};
use tactx::train::{Backend, TrainConfig};

fn preset(name: &str) -> TrainConfig {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments")
        .join(name);
    Experiment::load(&path).unwrap().train.unwrap()
}

fn batches(cfg: &TrainConfig, device: &Device) -> Vec<StepBatch> {
    let b = cfg.batch_size;
    let input = |k| {
        let s = cfg.model.input_shape(k);
        let shape: [usize; 4] = match s.as_slice() {
            [c] => [b, *c, 1, 1],
            [c, h, w] => [b, *c, *h, *w],
            _ => unreachable!(),
        };
        Tensor::<4>::random(shape, burn::tensor::Distribution::Normal(0.0, 1.0), device)
    };
    let eps = || {
        Tensor::<2>::random(
            [b, cfg.model.latent_dim],
            burn::tensor::Distribution::Normal(0.0, 1.0),
            device,
        )
    };
    PairDataset::ALL
        .iter()
        .map(|&pair| {
            let [i, j] = pair.sensors();
            StepBatch {
                pair,
                x: [input(i), input(j)],
                eps: [eps(), eps()],
            }
        })
        .collect()
}

/// `TACTX_BENCH_BACKEND` (a `--backend` name), flex by default.
fn backend() -> Backend {
    let name = std::env::var("TACTX_BENCH_BACKEND").unwrap_or_else(|_| "flex".into());
    <Backend as clap::ValueEnum>::from_str(&name, true).unwrap()
}

/// A model of preset `name` on the bench's backend, its optimizer and loss weights.
struct Run {
    cfg: TrainConfig,
    device: Device,
    model: Option<TactxModel>,
    optim: ModuleOptimizer,
    w: Weights,
}

impl Run {
    fn new(name: &str) -> Self {
        let cfg = preset(&format!("{name}.toml"));
        let device = backend().device().unwrap().autodiff();
        let model = Some(initial_model(&cfg, 42, &device));
        let (optim, w) = (optimizer(&cfg), cfg.loss.weights(cfg.epochs));
        Self {
            cfg,
            device,
            model,
            optim,
            w,
        }
    }

    fn batches(&self) -> Vec<StepBatch> {
        batches(&self.cfg, &self.device)
    }

    /// One step; one value read back so the step is complete, not merely queued.
    fn step(&mut self, b: Vec<StepBatch>) -> f32 {
        let model = self.model.take().unwrap();
        let (m, terms) = train_step(model, &mut self.optim, 1e-4, &self.cfg.loss, self.w, b);
        self.model = Some(m);
        terms[0].align.clone().into_scalar::<f32>()
    }
}

fn step(c: &mut Criterion, name: &str, samples: usize) {
    let mut run = Run::new(name);
    let mut g = c.benchmark_group("train_step");
    g.sample_size(samples);
    g.throughput(Throughput::Elements((3 * run.cfg.batch_size) as u64));
    let (cfg, device) = (run.cfg.clone(), run.device.clone());
    g.bench_function(name, |bench| {
        bench.iter_batched(
            || batches(&cfg, &device),
            |b| run.step(b),
            criterion::BatchSize::PerIteration,
        )
    });
    g.finish();
}

/// The median of `n` timed steps after one warm-up step, outside criterion (whose ten
/// samples at least would take ten minutes at the paper shapes on a CPU): the same count
/// and statistic as the PyTorch mirror's `--steps n`.
fn timed_steps(name: &str, n: usize) {
    let mut run = Run::new(name);
    let mut times = Vec::new();
    for k in 0..=n {
        let b = run.batches();
        let t = std::time::Instant::now();
        run.step(b);
        if k > 0 {
            times.push(t.elapsed().as_secs_f64());
        }
    }
    times.sort_by(f64::total_cmp);
    println!(
        "train_step/{name} ({:?}): median {:.1} ms/step (min {:.1}, max {:.1}) over {n} steps",
        backend(),
        times[n / 2] * 1e3,
        times[0] * 1e3,
        times[n - 1] * 1e3
    );
}

fn benches(c: &mut Criterion) {
    step(c, "ci", 10);
    match std::env::var("TACTX_BENCH_PAPER").as_deref() {
        Ok("0") => {}
        // TACTX_BENCH_PAPER=steps:N: the median of N steps instead of criterion's samples.
        Ok(v) if v.starts_with("steps:") => timed_steps("paper", v[6..].parse().unwrap()),
        _ => step(c, "paper", 10),
    }
}

criterion_group!(name = train; config = Criterion::default(); targets = benches);
criterion_main!(train);
