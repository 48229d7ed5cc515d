//! Renders Daimon frames of the root crate bench's contacts (`benches/sensor_models.rs`) in a
//! loop and prints the mean time per frame: the profiling and timing harness of the Daimon
//! model (`perf record -g` on it shows where a frame's time goes).
//!
//! `cargo run --release -p sensor_models --example daimon_frames -- [FRAMES] [CONTACT]`:
//! `FRAMES` per contact (default 300); `CONTACT` one of none, ball, cylinder, square, or all
//! (the default: the four, one after the other). With `DAIMON_STAGES=1` it also times the
//! stages on their own: the contact solve (`indentation`), the public `field` and `image`.

use std::time::Instant;

use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sensor_models::{Contact, Daimon, DaimonParams, SensorModel, SensorParams, Shape};

/// The bench's four contacts: none, a point (small ball), an edge (cylinder on its side) and
/// an area (flat square punch), 3 N each.
fn contacts() -> Vec<(&'static str, Contact)> {
    let id = UnitQuaternion::identity();
    let side = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2);
    let ball = Shape::Sphere { radius: 0.004 };
    vec![
        ("none", Contact::pressed(ball.clone(), id, [0.0, 0.0], 0.0)),
        ("ball", Contact::pressed(ball, id, [0.001, -0.002], 3.0)),
        (
            "cylinder",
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
            "square",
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

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let frames: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(300);
    let only = args.get(2).cloned().filter(|o| o != "all");
    let stages = std::env::var("DAIMON_STAGES").is_ok_and(|v| v == "1");
    let model = Daimon::new(DaimonParams::builtin());
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for (name, contact) in contacts() {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        // One warm-up frame, then the timed loop.
        std::hint::black_box(model.observe(&contact, &mut rng));
        let (t0, c0) = (Instant::now(), cpu_seconds());
        for _ in 0..frames {
            std::hint::black_box(model.observe(&contact, &mut rng));
        }
        let per = t0.elapsed().as_secs_f64() / frames as f64;
        let cpu = (cpu_seconds() - c0) / frames as f64;
        if !stages {
            println!(
                "{name:>8}: {:7.3} ms/frame wall ({:5.0} frames/s), {:7.3} ms/frame on the CPU",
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
            "{name:>8}: {:7.3} ms/frame ({:5.0} frames/s); solve {solve:.3}, field {field_ms:.3}, \
             image {image:.3} ms; {} solver iterations",
            per * 1e3,
            1.0 / per,
            field.solution.iterations
        );
    }
}

/// CPU time this process has spent in user and system mode (s), from `/proc/self/stat`
/// (clock ticks of 10 ms: time loops of a second or more). On a machine shared with other
/// work the wall time per frame includes waiting for a core; this does not. NaN where
/// `/proc` is missing.
fn cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/self/stat") else {
        return f64::NAN;
    };
    // Fields 14 and 15 (utime, stime), counted after the parenthesised command name.
    let after = &stat[stat.rfind(')').map_or(0, |i| i + 1)..];
    let f: Vec<f64> = after
        .split_whitespace()
        .skip(11)
        .take(2)
        .filter_map(|v| v.parse().ok())
        .collect();
    f.iter().sum::<f64>() / 100.0
}
