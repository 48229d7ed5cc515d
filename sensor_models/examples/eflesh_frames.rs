//! Renders eFlesh frames of the root crate bench's contacts (`benches/sensor_models.rs`) in a
//! loop and prints the mean time per frame: the timing harness of the eFlesh model.
//!
//! `cargo run --release -p sensor_models --example eflesh_frames -- [FRAMES] [CONTACT]`:
//! `FRAMES` per contact (default 3000); `CONTACT` one of none, small_ball_3N, cylinder_3N,
//! square_3N, square_3N_twisted (`sensor_models::speed_contacts`), shear, or all (the default: all of them, one after the other).

use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sensor_models::{Contact, EFlesh, EFleshParams, SensorParams, speed_contacts};

mod common;

/// The bench's contacts (`sensor_models::speed_contacts`) and the ball sliding under a
/// tangential load.
fn contacts() -> Vec<(&'static str, Contact)> {
    let mut all = speed_contacts();
    let ball = all[1].1.clone();
    all.push((
        "shear",
        Contact {
            tangential_force: [1.0, 0.5],
            slip: [2e-4, 1e-4],
            sliding: true,
            ..ball
        },
    ));
    all
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let frames: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(3000);
    let only = args.get(2).cloned().filter(|o| o != "all");
    let t0 = Instant::now();
    let model = EFlesh::new(EFleshParams::builtin());
    println!("model build: {:.3} ms", t0.elapsed().as_secs_f64() * 1e3);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for (name, contact) in contacts() {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        let (per, cpu) = common::time_observe(&model, &contact, frames, &mut rng);
        println!(
            "{name:>13}: {:7.4} ms/frame wall ({:6.0} frames/s), {:7.4} ms/frame on the CPU",
            per * 1e3,
            1.0 / per,
            cpu * 1e3
        );
    }
}
