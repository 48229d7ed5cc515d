//! Renders Daimon frames of the root crate bench's contacts (`benches/sensor_models.rs`) in a
//! loop and prints the mean time per frame: the profiling and timing harness of the Daimon
//! model (`perf record -g` on it shows where a frame's time goes).
//!
//! `cargo run --release -p sensor_models --example daimon_frames -- [FRAMES] [CONTACT]`:
//! `FRAMES` per contact (default 300); `CONTACT` one of none, small_ball_3N, cylinder_3N,
//! square_3N, square_3N_twisted (`sensor_models::speed_contacts`), or all
//! (the default: all of them, one after the other). With `DAIMON_STAGES=1` it also times the
//! stages on their own: the contact solve (`indentation`), the public `field` and `image`.

use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sensor_models::{Daimon, DaimonParams, SensorModel, SensorParams, speed_contacts};

mod common;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let frames: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(300);
    let only = args.get(2).cloned().filter(|o| o != "all");
    let stages = std::env::var("DAIMON_STAGES").is_ok_and(|v| v == "1");
    let model = Daimon::new(DaimonParams::builtin());
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for (name, contact) in speed_contacts() {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        let (per, cpu) = common::time_observe(&model, &contact, frames, &mut rng);
        if !stages {
            println!(
                "{name:>13}: {:7.3} ms/frame wall ({:5.0} frames/s), {:7.3} ms/frame on the CPU",
                per * 1e3,
                1.0 / per,
                cpu * 1e3
            );
            continue;
        }
        // The stages on their own: the contact solve, the deformation field (solve included)
        // and the camera (blur, noise, quantization).
        let time = |f: &mut dyn FnMut()| {
            let t0 = Instant::now();
            for _ in 0..frames {
                f();
            }
            t0.elapsed().as_secs_f64() / frames as f64 * 1e3
        };
        let solve = time(&mut || {
            std::hint::black_box(model.indentation(&contact));
        });
        let field = model.field(&contact);
        let field_ms = time(&mut || {
            std::hint::black_box(model.field(&contact));
        });
        let image = time(&mut || {
            std::hint::black_box(model.image(&field, &mut rng));
        });
        println!(
            "{name:>13}: {:7.3} ms/frame ({:5.0} frames/s); solve {solve:.3}, field {field_ms:.3}, \
             image {image:.3} ms; {} solver iterations",
            per * 1e3,
            1.0 / per,
            field.solution.iterations
        );
    }
}
