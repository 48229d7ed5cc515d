//! One simulated grasp trajectory (54 frames): the rapier scene alone, and the scene with
//! both fingers' sensors observed (the work of one trajectory of a paired dataset).

use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sim::{ProtocolConfig, Simulator};
use tactx::sensors::SensorSet;

fn bench(c: &mut Criterion) {
    let assets = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets");
    let sim = Simulator::load(
        &assets.join("franka_hand.urdf"),
        &assets.join("indentors.toml"),
    )
    .unwrap();
    let sensors = SensorSet::load(&assets.join("sensors")).unwrap();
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
criterion_main!(benches);
