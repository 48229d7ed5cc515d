//! One simulated grasp trajectory (54 frames): the rapier scene alone, and the scene with
//! both fingers' sensors observed (the work of one trajectory of a paired dataset).

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sim::{ProtocolConfig, Simulator};
use tactx::sensors::SensorSet;

/// The shipped gripper, catalogue and sensor models.
fn shipped_assets() -> (Simulator, SensorSet) {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let sim = Simulator::load(
        &assets.join("franka_hand.urdf"),
        &assets.join("indentors.toml"),
    )
    .unwrap();
    (sim, SensorSet::load(&assets.join("sensors")).unwrap())
}

fn bench(c: &mut Criterion) {
    let (sim, sensors) = shipped_assets();
    let cfg = ProtocolConfig::default();
    let mut g = c.benchmark_group("trajectory");
    for name in ["small_ball", "square"] {
        g.bench_function(format!("physics/{name}"), |b| {
            b.iter(|| sim.simulate(name, &cfg, 42, 7).unwrap())
        });
    }
    for (label, pair) in [
        (
            "DE",
            [
                sensor_models::SensorKind::Daimon,
                sensor_models::SensorKind::EFlesh,
            ],
        ),
        (
            "EF",
            [
                sensor_models::SensorKind::EFlesh,
                sensor_models::SensorKind::FlexiTac,
            ],
        ),
    ] {
        g.bench_function(format!("physics+sensors/{label}/small_ball"), |b| {
            b.iter(|| {
                let t = sim.simulate("small_ball", &cfg, 42, 7).unwrap();
                let mut rng = ChaCha8Rng::seed_from_u64(1);
                let mut n = 0;
                for f in &t.frames {
                    for (side, kind) in pair.iter().enumerate() {
                        let _ = sensors.get(*kind).observe(&f.contacts[side], &mut rng);
                        n += 1;
                    }
                }
                n
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(5));
    targets = bench
}

/// One trajectory of the paired dataset, both fingers observed and its shard written to disk
/// (a fresh id each iteration, so nothing is resumed), for each kind of pair.
fn bench_generate(c: &mut Criterion) {
    use sensor_models::SensorKind::*;
    use tactx::dataset::pairing::Mounting;
    let (sim, sensors) = shipped_assets();
    let exp_path = Path::new(env!("CARGO_MANIFEST_DIR")).join("experiments/ci.toml");
    let exp = tactx::experiment::Experiment::load(&exp_path).unwrap();
    let text = std::fs::read_to_string(&exp_path).unwrap();
    let spec = tactx::dataset::generate::Generation {
        grasping: exp.grasping(),
        dataset: exp.dataset.as_ref().unwrap(),
        preset_text: &text,
        assets: &tactx::assets::AssetPaths::new(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("assets"),
        ),
    };
    let out = tempfile::tempdir().unwrap();
    let mut g = c.benchmark_group("generate");
    let mut id = 0u64;
    for m in [
        Mounting {
            left: Daimon,
            right: EFlesh,
        },
        Mounting {
            left: EFlesh,
            right: FlexiTac,
        },
        Mounting {
            left: FlexiTac,
            right: Daimon,
        },
    ] {
        g.bench_function(format!("one_trajectory_to_disk/{}", m.label()), |b| {
            b.iter(|| {
                id += 1;
                tactx::dataset::generate::write_trajectory(
                    &sim,
                    &sensors,
                    &spec,
                    out.path(),
                    m,
                    "square",
                    id,
                )
                .unwrap()
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = generate_benches;
    config = Criterion::default().sample_size(10).measurement_time(std::time::Duration::from_secs(5));
    targets = bench_generate
}

criterion_main!(benches, generate_benches);
