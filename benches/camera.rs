//! One RGB camera frame (`sim::camera::render`) at the paper's size (224 x 308) and the CI
//! size (56 x 77), with and without shadows, on a small table-top scene built from rapier
//! colliders directly: a table, a box, a ball, a lying cylinder, a capsule (as the arm's
//! links) and a convex wedge (as the wedge indentors).
//!
//! Needs `rapier3d` among the root crate's dev-dependencies.

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{Point3, Vector3};
use rapier3d::prelude::*;
use sim::camera::{Appearance, CameraSpec, look_at, render};

/// The table-top scene (z up, metres; the table top at z = 0) and its colours.
fn table_top() -> (PhysicsWorld, Appearance) {
    let mut w = PhysicsWorld::new();
    w.gravity = Vector::ZERO;
    let mut scene = Appearance::default();
    let mut fixed = |pos: [f32; 3], c: ColliderBuilder, rgb: [f32; 3]| {
        let body = RigidBodyBuilder::fixed().translation(Vector::new(pos[0], pos[1], pos[2]));
        let h = w.insert(body, c).1;
        scene.albedo.insert(h, rgb);
    };
    let wedge = [
        Vector::new(-0.03, -0.02, -0.02),
        Vector::new(0.03, -0.02, -0.02),
        Vector::new(-0.03, 0.02, -0.02),
        Vector::new(0.03, 0.02, -0.02),
        Vector::new(0.0, -0.02, 0.03),
        Vector::new(0.0, 0.02, 0.03),
    ];
    fixed(
        [0.0, 0.0, -0.02],
        ColliderBuilder::cuboid(0.4, 0.3, 0.02),
        [0.55, 0.45, 0.35],
    );
    fixed(
        [0.0, 0.0, 0.04],
        ColliderBuilder::cuboid(0.04, 0.04, 0.04),
        [0.2, 0.6, 0.2],
    );
    fixed(
        [0.12, -0.1, 0.03],
        ColliderBuilder::ball(0.03),
        [0.8, 0.1, 0.1],
    );
    fixed(
        [-0.1, 0.12, 0.025],
        ColliderBuilder::cylinder(0.03, 0.025),
        [0.1, 0.3, 0.8],
    );
    fixed(
        [0.15, 0.15, 0.03],
        ColliderBuilder::capsule_z(0.02, 0.01),
        [0.9, 0.9, 0.9],
    );
    fixed(
        [-0.15, -0.12, 0.02],
        ColliderBuilder::convex_hull(&wedge).unwrap(),
        [0.7, 0.6, 0.1],
    );
    w.step();
    (w, scene)
}

fn bench(c: &mut Criterion) {
    let (world, scene) = table_top();
    let pose = look_at(
        &Point3::new(0.6, -0.5, 0.5),
        &Point3::new(0.0, 0.0, 0.05),
        &Vector3::z(),
    )
    .unwrap();
    let mut g = c.benchmark_group("camera");
    for (label, spec) in [("paper", CameraSpec::PAPER), ("ci", CameraSpec::CI)] {
        for shadows in [true, false] {
            let scene = Appearance {
                shadows,
                ..scene.clone()
            };
            let name = format!(
                "{label}/{}x{}/{}",
                spec.height,
                spec.width,
                if shadows { "shadows" } else { "no_shadows" }
            );
            g.bench_function(name, |b| b.iter(|| render(&world, &pose, &spec, &scene)));
        }
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(std::time::Duration::from_secs(3));
    targets = bench
}
criterion_main!(benches);
