//! One TactX training step (a batch from each of D_DE, D_EF and D_FD, forward, backward, Adam)
//! at the shapes of the `ci` and `paper` presets, on burn's flex CPU backend.
//!
//! `cargo bench --bench train` (set TACTX_BENCH_PAPER=0 to skip the paper shapes, whose step
//! takes tens of seconds on a CPU). Throughput is reported as training pairs per second (three
//! pair datasets x batch size per step).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};

use burn::prelude::*;
use tactx::dataset::pairing::PairDataset;
use tactx::experiment::Experiment;
use tactx::train::TrainConfig;
use tactx::train::trainer::{StepBatch, initial_model, optimizer, train_step};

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

fn step(c: &mut Criterion, name: &str, samples: usize) {
    let cfg = preset(&format!("{name}.toml"));
    let device = burn::tensor::Device::flex().autodiff();
    let mut model = Some(initial_model(&cfg, 42, &device));
    let mut optim = optimizer(&cfg);
    let w = cfg.loss.weights(cfg.epochs);
    let mut g = c.benchmark_group("train_step");
    g.sample_size(samples);
    g.throughput(Throughput::Elements((3 * cfg.batch_size) as u64));
    g.bench_function(name, |bench| {
        bench.iter_batched(
            || batches(&cfg, &device),
            |b| {
                let (m, terms) =
                    train_step(model.take().unwrap(), &mut optim, 1e-4, &cfg.loss, w, b);
                // Read one value back so the step is complete, not merely queued.
                let v = terms[0].align.clone().into_scalar::<f32>();
                model = Some(m);
                v
            },
            criterion::BatchSize::PerIteration,
        )
    });
    g.finish();
}

fn benches(c: &mut Criterion) {
    step(c, "ci", 10);
    if std::env::var("TACTX_BENCH_PAPER").as_deref() != Ok("0") {
        step(c, "paper", 10);
    }
}

criterion_group!(name = train; config = Criterion::default(); targets = benches);
criterion_main!(train);
