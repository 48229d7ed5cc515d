//! One closed-loop control step of a rollout (`tactx::policy::rollout::run_episode`): the
//! arm's physics, both cameras, both fingers observed through eFlesh and FlexiTac, and the
//! policy's action, on the `ci` preset's pick-and-place scene and cameras. Two policies:
//! the scripted expert (what a demonstration step costs) and an ACT policy in the `ci`
//! shapes (untrained; raw eFlesh tokens; temporal ensembling, so the network is queried
//! every step, as in every evaluation rollout). Each sample runs whole episodes of at most
//! 2 s (60 control steps) and reports the time per control step, episode setup included.
//!
//! `cargo bench --bench rollout`

use std::time::{Duration, Instant};

use criterion::{Criterion, criterion_group, criterion_main};

use sensor_models::SensorKind;
use sim::task::TaskKind;
use tactx::assets::AssetPaths;
use tactx::config::Experiment;
use tactx::imitation::checkpoint::PolicyMeta;
use tactx::imitation::data::{PolicyNorm, Stats, Tactile};
use tactx::imitation::deploy::{ActPolicy, Execution};
use tactx::imitation::{Variant, act_config};
use tactx::policy::rollout::{Harness, run_episode};
use tactx::policy::{ExpertPolicy, Policy, load_assets};
use tactx::train::Backend;

/// Time per control step over whole episodes, until `iters` steps have run.
fn per_step(iters: u64, h: &Harness, policy: &mut dyn Policy) -> Duration {
    let (mut steps, mut id) = (0u64, 0u64);
    let t = Instant::now();
    while steps < iters {
        steps += run_episode(h, policy, id, false, None).unwrap().steps;
        id += 1;
    }
    t.elapsed().mul_f64(iters as f64 / steps as f64)
}

fn rollout_benches(c: &mut Criterion) {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let preset = root.join("experiments/ci.toml");
    let text = std::fs::read_to_string(&preset).unwrap();
    let exp = Experiment::from_text(&text, &preset).unwrap();
    let mut tasks = exp.tasks.clone().unwrap_or_default();
    tasks.pick_and_place.time_limit_s = 2.0;
    let cameras = exp.demos.clone().unwrap_or_default().cameras;
    let policy_cfg = exp.policy.clone().unwrap_or_default();
    let (arm, sensors) = load_assets(&AssetPaths::new(root.join("assets"))).unwrap();
    let observe = [SensorKind::EFlesh, SensorKind::FlexiTac];
    let h = Harness {
        arm: &arm,
        tasks: &tasks,
        task: TaskKind::PickAndPlace,
        seed: exp.seed,
        sensors: &sensors,
        observe: &observe,
        cameras: Some(&cameras),
    };
    let mut g = c.benchmark_group("rollout");
    g.sample_size(10);
    g.bench_function("control_step/expert", |b| {
        let mut expert = ExpertPolicy::new(true);
        b.iter_custom(|iters| per_step(iters, &h, &mut expert))
    });

    let device = Backend::Flex.device().unwrap();
    let a = act_config(&policy_cfg.model, Variant::Raw, SensorKind::EFlesh, 2, 16);
    let unit = |n: usize| Stats {
        mean: vec![0.0; n],
        std: vec![1.0; n],
    };
    let meta = PolicyMeta {
        variant: Variant::Raw,
        sensor: SensorKind::EFlesh,
        task: TaskKind::PickAndPlace.name().into(),
        act: a.clone(),
        norm: PolicyNorm {
            state: unit(8),
            action: unit(8),
            tactile: Some(unit(15)),
        },
        daimon_composite: [0, 0],
        latent_space: None,
        tactx_run: None,
        contact: Vec::new(),
        preset: text.clone(),
        preset_sha256: String::new(),
        steps: 0,
    };
    let mut act = ActPolicy::new(
        a.init(&device),
        meta,
        Tactile::Raw(SensorKind::EFlesh),
        SensorKind::EFlesh,
        Execution::Ensemble(0.01),
        &device,
    );
    g.bench_function("control_step/act_ci_ensembled", |b| {
        b.iter_custom(|iters| per_step(iters, &h, &mut act))
    });
    g.finish();
}

criterion_group!(benches, rollout_benches);
criterion_main!(benches);
