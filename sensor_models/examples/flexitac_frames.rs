//! Reads FlexiTac frames of the root crate bench's contacts (`benches/sensor_models.rs`) in
//! a loop and prints the mean time per frame: the timing harness of the FlexiTac model.
//!
//! `cargo run --release -p sensor_models --example flexitac_frames -- [FRAMES] [CONTACT]
//! [PARAMS]`: `FRAMES` per contact (default 300); `CONTACT` one of none, small_ball_3N,
//! cylinder_3N, square_3N, square_3N_twisted (`sensor_models::speed_contacts`), or all (the
//! default: all of them, one after the other); `PARAMS` default (the
//! shipped `flexitac.toml`) or sourced (`FlexiTacParams::sourced_board`: idle lines held
//! low, 10 kohm, the laminate's bed, 8 subcells). Each contact is timed twice: stateless
//! (`observe`, a fresh film every frame) and as one trajectory at 30 Hz (`observe_step`
//! carrying the film's hysteresis and creep from frame to frame).

use std::time::Instant;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sensor_models::{
    FlexiTac, FlexiTacParams, SensorModel, SensorParams, TrajectoryState, speed_contacts,
};

mod common;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let frames: usize = args.get(1).and_then(|s| s.parse().ok()).unwrap_or(300);
    let only = args.get(2).cloned().filter(|o| o != "all");
    let params = match args.get(3).map(String::as_str) {
        None | Some("default") => FlexiTacParams::builtin(),
        Some("sourced") => FlexiTacParams::sourced_board(),
        Some(other) => {
            eprintln!("PARAMS is default or sourced, not {other}");
            std::process::exit(2);
        }
    };
    let model = FlexiTac::new(params);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for (name, contact) in speed_contacts() {
        if only.as_deref().is_some_and(|o| o != name) {
            continue;
        }
        let (per, cpu) = common::time_observe(&model, &contact, frames, &mut rng);
        let mut film = TrajectoryState::new();
        let t1 = Instant::now();
        for k in 0..frames {
            let time = k as f64 / 30.0;
            std::hint::black_box(model.observe_step(&contact, time, &mut film, &mut rng));
        }
        let per_film = t1.elapsed().as_secs_f64() / frames as f64;
        println!(
            "{name:>13}: {:7.3} ms/frame wall ({:5.0} frames/s), {:7.3} ms/frame on the CPU; \
             {:7.3} ms/frame with the film carried",
            per * 1e3,
            1.0 / per,
            cpu * 1e3,
            per_film * 1e3
        );
    }
}
