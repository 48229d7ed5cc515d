//! ACT: one training step (batch of the preset, forward with the CVAE posterior, L1 + KL,
//! backward, global-norm clipping, AdamW) and one inference (batch 1, z = 0), at the shapes
//! of the `ci` and `paper` presets' `[policy]` (a TactX-latent policy: one 16-D token per
//! finger) with their cameras, on burn's flex CPU backend.
//!
//! `cargo bench --bench act` (TACTX_BENCH_PAPER=0 skips the paper shapes, whose training
//! step takes seconds on a CPU).

use criterion::{Criterion, criterion_group, criterion_main};

use act::{Act, ActConfig, ActInput, ActTarget, TactileInput};
use burn::optim::AdamWConfig;
use burn::prelude::*;
use burn::tensor::Distribution;
use sensor_models::SensorKind;
use tactx::config::PolicyConfig;
use tactx::experiment::Experiment;
use tactx::imitation::trainer::{StepInput, train_step};
use tactx::imitation::{Variant, act_config};

fn preset(name: &str) -> (PolicyConfig, ActConfig, [usize; 2]) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("experiments")
        .join(name);
    let exp = Experiment::load(&path).unwrap();
    let p = exp.policy.unwrap_or_default();
    let cams = exp.demos.unwrap_or_default().cameras;
    let a = act_config(&p.model, Variant::Tactx, SensorKind::EFlesh, 2, 16);
    (p, a, [cams.cam0.height as usize, cams.cam0.width as usize])
}

fn input(a: &ActConfig, [h, w]: [usize; 2], b: usize, d: &Device) -> ActInput {
    let n = Distribution::Normal(0.0, 1.0);
    ActInput {
        images: Tensor::<5>::random([b, a.cameras, 3, h, w], n, d),
        state: Tensor::<2>::random([b, a.state_dim], n, d),
        tactile: Some(TactileInput::Vectors(Tensor::<3>::random([b, 2, 16], n, d))),
    }
}

fn bench(c: &mut Criterion, name: &str, samples: usize) {
    let (p, a, hw) = preset(&format!("{name}.toml"));
    let ad = Device::flex().autodiff();
    let b = p.batch_size;
    let mut model: Option<Act> = Some(a.init(&ad));
    let mut optim = AdamWConfig::new().with_weight_decay(1e-4).init();
    let mut g = c.benchmark_group("act");
    g.sample_size(samples);
    g.bench_function(format!("train_step/{name}"), |bench| {
        bench.iter(|| {
            let n = Distribution::Normal(0.0, 1.0);
            let s = StepInput {
                input: input(&a, hw, b, &ad),
                target: ActTarget {
                    actions: Tensor::<3>::random([b, a.chunk, a.action_dim], n, &ad),
                    valid: Tensor::<2>::ones([b, a.chunk], &ad),
                },
                eps: Tensor::<2>::random([b, a.latent_dim], n, &ad),
                seed: 1,
                kl_weight: 1.0,
                clip: 10.0,
            };
            let (m, v) = train_step(model.take().unwrap(), &mut optim, p.learning_rate.into(), s);
            model = Some(m);
            v
        })
    });
    let inference = model.take().unwrap().valid();
    let d = Device::flex();
    g.bench_function(format!("inference/{name}"), |bench| {
        bench.iter(|| inference.forward(input(&a, hw, 1, &d), None).actions)
    });
    g.finish();
}

fn act_benches(c: &mut Criterion) {
    bench(c, "ci", 20);
    if std::env::var("TACTX_BENCH_PAPER").as_deref() != Ok("0") {
        bench(c, "paper", 10);
    }
}

criterion_group!(benches, act_benches);
criterion_main!(benches);
