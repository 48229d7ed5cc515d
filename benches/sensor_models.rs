//! Frames per second of each sensor model at native resolution, for a point contact (small
//! ball), an edge (cylinder on its side) and an area (flat square punch), and for a frame
//! without contact.

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sensor_models::{
    Contact, Daimon, DaimonParams, EFlesh, EFleshParams, FlexiTac, FlexiTacParams, SensorModel,
    SensorParams, Shape,
};

fn contacts() -> Vec<(&'static str, Contact)> {
    let id = UnitQuaternion::identity();
    let side = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2);
    vec![
        (
            "none",
            Contact::pressed(Shape::Sphere { radius: 0.004 }, id, [0.0, 0.0], 0.0),
        ),
        (
            "small_ball_3N",
            Contact::pressed(Shape::Sphere { radius: 0.004 }, id, [0.001, -0.002], 3.0),
        ),
        (
            "cylinder_3N",
            Contact::pressed(
                Shape::Cylinder {
                    radius: 0.004,
                    half_length: 0.015,
                },
                side,
                [0.0, 0.0],
                3.0,
            ),
        ),
        (
            "square_3N",
            Contact::pressed(
                Shape::Cuboid {
                    half_extents: [0.006, 0.006, 0.01],
                },
                id,
                [0.0, 0.0],
                3.0,
            ),
        ),
    ]
}

fn bench(c: &mut Criterion) {
    let models: Vec<(&str, Box<dyn SensorModel>)> = vec![
        ("daimon", Box::new(Daimon::new(DaimonParams::builtin()))),
        ("eflesh", Box::new(EFlesh::new(EFleshParams::builtin()))),
        (
            "flexitac",
            Box::new(FlexiTac::new(FlexiTacParams::builtin())),
        ),
    ];
    for (name, model) in &models {
        let mut g = c.benchmark_group(format!("observe/{name}"));
        g.throughput(Throughput::Elements(1));
        for (label, contact) in contacts() {
            let mut rng = ChaCha8Rng::seed_from_u64(1);
            g.bench_with_input(
                BenchmarkId::from_parameter(label),
                &contact,
                |b, contact| b.iter(|| model.observe(contact, &mut rng)),
            );
        }
        g.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
