//! The manipulation tasks: each scripted expert succeeds with touch, and touch matters.

use std::path::{Path, PathBuf};

use sim::arm::PandaArm;
use sim::task::{Episode, Expert, TaskKind, TasksConfig};

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets")
        .join(name)
}

fn panda() -> PandaArm {
    PandaArm::load(&asset("franka_panda.urdf"), &asset("franka_hand.urdf")).unwrap()
}

/// Runs episode `e` of `task` with the expert; returns (success, steps).
fn run(arm: &PandaArm, cfg: &TasksConfig, task: TaskKind, e: u64, tactile: bool) -> (bool, u64) {
    let mut ep = Episode::new(arm, cfg, task, 7, e).unwrap();
    let mut expert = Expert::new(&ep, tactile);
    while !ep.timed_out() {
        let a = expert.act(&mut ep);
        ep.step(&a);
    }
    (ep.success(), ep.steps())
}

/// Successes of the expert with and without touch over episodes `0..n` of `task`.
fn rates(arm: &PandaArm, cfg: &TasksConfig, task: TaskKind, n: u64) -> (usize, usize) {
    let ok = |tactile| {
        (0..n)
            .filter(|&e| run(arm, cfg, task, e, tactile).0)
            .count()
    };
    (ok(true), ok(false))
}

#[test]
fn touch_places_the_object_inserts_the_peg_and_turns_the_bar() {
    let arm = panda();
    let cfg = TasksConfig::default();
    for task in [
        TaskKind::PickAndPlace,
        TaskKind::Insertion,
        TaskKind::Reorientation,
    ] {
        let (with, without) = rates(&arm, &cfg, task, 4);
        assert!(
            with >= 3 && with > without,
            "{task}: {with}/4 with touch, {without}/4 without"
        );
    }
}

#[test]
fn wiping_holds_the_force_band_only_with_touch() {
    let arm = panda();
    let cfg = TasksConfig::default();
    let (with, without) = rates(&arm, &cfg, TaskKind::Wiping, 2);
    assert!(
        with == 2 && without < 2,
        "{with}/2 with touch, {without}/2 without"
    );
}

#[test]
fn episodes_are_seeded_and_bad_task_names_are_refused() {
    let arm = panda();
    let cfg = TasksConfig::default();
    let a = sim::task::Setup::draw(&cfg, TaskKind::Insertion, 7, 3);
    assert_eq!(a, sim::task::Setup::draw(&cfg, TaskKind::Insertion, 7, 3));
    assert_ne!(a, sim::task::Setup::draw(&cfg, TaskKind::Insertion, 7, 4));
    // Two runs of one episode end in the same state, to the bit.
    let end = || {
        let mut ep = Episode::new(&arm, &cfg, TaskKind::PickAndPlace, 7, 1).unwrap();
        let mut expert = Expert::new(&ep, true);
        for _ in 0..60 {
            let act = expert.act(&mut ep);
            ep.step(&act);
        }
        ep.world().state()
    };
    assert_eq!(end(), end());
    let err = TaskKind::parse("juggling").unwrap_err().to_string();
    assert!(
        err.contains("juggling") && err.contains("insertion"),
        "{err}"
    );
    let mut bad = cfg.clone();
    bad.insertion.clearance = -1.0;
    let err = Episode::new(&arm, &bad, TaskKind::Insertion, 7, 0)
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("insertion.clearance"), "{err}");
}

#[test]
#[ignore = "survey: run with --release --ignored --nocapture"]
fn survey_expert_success_with_and_without_touch() {
    let arm = panda();
    let cfg = TasksConfig::default();
    let n: u64 = std::env::var("TACTX_SURVEY_EPISODES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10);
    let only = std::env::var("TACTX_SURVEY_TASKS").unwrap_or_default();
    for task in TaskKind::ALL {
        if !only.is_empty() && !only.split(',').any(|t| t == task.name()) {
            continue;
        }
        for tactile in [true, false] {
            let t0 = std::time::Instant::now();
            let ok = (0..n)
                .filter(|&e| run(&arm, &cfg, task, e, tactile).0)
                .count();
            println!(
                "{task:20} tactile={tactile:5} success {ok}/{n} ({:.1} s)",
                t0.elapsed().as_secs_f64()
            );
        }
    }
}

#[test]
#[ignore = "debug trace: TACTX_TRACE=task:episode:tactile, --release --ignored --nocapture"]
fn trace_one_episode() {
    let spec = std::env::var("TACTX_TRACE").unwrap_or("insertion:0:true".into());
    let parts: Vec<&str> = spec.split(':').collect();
    let task = TaskKind::parse(parts[0]).unwrap();
    let e: u64 = parts[1].parse().unwrap();
    let tactile: bool = parts[2].parse().unwrap();
    let arm = panda();
    let cfg = TasksConfig::default();
    let mut ep = Episode::new(&arm, &cfg, task, 7, e).unwrap();
    let mut expert = Expert::new(&ep, tactile);
    println!("setup {:?}", ep.setup());
    while !ep.timed_out() {
        let a = expert.act(&mut ep);
        ep.step(&a);
        if ep.steps().is_multiple_of(10) {
            let p = ep.world().object_pose(ep.object()).translation;
            let tcp = ep
                .world()
                .arm()
                .pose(sim::arm::EndEffector::Tcp)
                .translation;
            let press = expert.press(&mut ep);
            let f = ep.world_mut().touches().map(|t| t.contact.normal_force);
            let edge =
                sim::task::touch::edge_angle(&ep.world_mut().touch(sim::Side::Left).contact, None);
            println!(
                "     normal {:.2} {:.2} ease {:.5} edge {:?} tracked {:.1}",
                f[0],
                f[1],
                expert.ease(),
                edge.map(f64::to_degrees),
                expert.edge().to_degrees()
            );
            println!(
                "{:4} {:10} obj ({:.4} {:.4} {:.4}) tcp ({:.4} {:.4} {:.4}) open {:.4} press {:6.2} off {:.4} cov {:.2} turn {:.1} ok {}",
                ep.steps(),
                expert.phase(),
                p.x,
                p.y,
                p.z,
                tcp.x,
                tcp.y,
                tcp.z,
                ep.world().state().opening,
                press,
                expert.offset(),
                ep.coverage(),
                ep.turn_in_hand().to_degrees(),
                ep.success()
            );
        }
    }
}

#[test]
#[ignore = "the tactile reorientation, episode by episode: --release --ignored --nocapture"]
fn trace_the_tactile_reorientation() {
    // How far the tactile expert eased the grip and for how long, per episode of seed 99
    // (TACTX_CALIBRATION_SEED), apart from the seeds the success rates are measured on.
    let arm = panda();
    let cfg = TasksConfig::default();
    let (mut ease_sum, mut steps_sum) = (0.0, 0.0);
    let seed = std::env::var("TACTX_CALIBRATION_SEED")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(99);
    for e in 0..10 {
        let mut ep = Episode::new(&arm, &cfg, TaskKind::Reorientation, seed, e).unwrap();
        let mut expert = Expert::new(&ep, true);
        while !ep.timed_out() {
            let a = expert.act(&mut ep);
            ep.step(&a);
        }
        let (ease, steps) = expert.eased();
        let p = ep.world().object_pose(ep.object()).translation;
        println!(
            "episode {e}: eased to {:.1} um in {steps} steps, turned {:.1} deg, bar at z {:.3}, \
             w {:.3}, opening {:.4}, success {}",
            ease * 1e6,
            ep.turn_in_hand().to_degrees(),
            p.z,
            ep.world().object_angular_speed(ep.object()),
            ep.world().state().opening,
            ep.success()
        );
        ease_sum += ease;
        steps_sum += steps as f64;
    }
    println!(
        "means: {:.1} um, {:.0} steps",
        ease_sum / 10.0 * 1e6,
        steps_sum / 10.0
    );
}

#[test]
#[ignore = "timing: run with --release --ignored --nocapture"]
fn time_one_control_step_of_a_demonstration() {
    use rand::SeedableRng;
    use sensor_models::{Daimon, DaimonParams, EFlesh, EFleshParams, FlexiTac, FlexiTacParams};
    use sensor_models::{SensorModel, SensorParams};
    use sim::camera::CameraSpec;
    use std::time::Instant;
    let arm = panda();
    let cfg = TasksConfig::default();
    let dir = asset("sensors");
    let daimon = Daimon::new(DaimonParams::load(&dir.join("daimon.toml")).unwrap());
    let eflesh = EFlesh::new(EFleshParams::load(&dir.join("eflesh.toml")).unwrap());
    let flexitac = FlexiTac::new(FlexiTacParams::load(&dir.join("flexitac.toml")).unwrap());
    let models: [(&str, &dyn SensorModel); 3] = [
        ("daimon", &daimon),
        ("eflesh", &eflesh),
        ("flexitac", &flexitac),
    ];
    for task in TaskKind::ALL {
        let mut ep = Episode::new(&arm, &cfg, task, 7, 0).unwrap();
        let mut expert = Expert::new(&ep, true);
        let appearance = ep.world().appearance();
        let ci = sim::task::Cameras::default();
        let paper = sim::task::Cameras {
            cam0: CameraSpec::PAPER,
            cam1: CameraSpec::PAPER,
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let (mut physics, mut cam_ci, mut cam_paper) = (0.0, 0.0, 0.0);
        let mut sensors = [0.0; 3];
        let mut steps = 0;
        let start = Instant::now();
        while !ep.timed_out() {
            let t = Instant::now();
            let touches = ep.world_mut().touches();
            for (k, (_, m)) in models.iter().enumerate() {
                let t = Instant::now();
                for touch in &touches {
                    std::hint::black_box(m.observe(&touch.contact, &mut rng));
                }
                sensors[k] += t.elapsed().as_secs_f64();
            }
            let _ = t;
            let t = Instant::now();
            std::hint::black_box(ep.world().render(&ci, &appearance));
            cam_ci += t.elapsed().as_secs_f64();
            if steps % 10 == 0 {
                let t = Instant::now();
                std::hint::black_box(ep.world().render(&paper, &appearance));
                cam_paper += t.elapsed().as_secs_f64() * 10.0;
            }
            let a = expert.act(&mut ep);
            let t = Instant::now();
            ep.step(&a);
            physics += t.elapsed().as_secs_f64();
            steps += 1;
        }
        let ms = |s: f64| 1e3 * s / steps as f64;
        println!(
            "{task:20} {steps} steps, {:.1} s: per step physics {:.2} ms, both cameras {:.2} ms \
             (56 x 77) / {:.1} ms (224 x 308), both fingers daimon {:.2} / eflesh {:.3} / \
             flexitac {:.3} ms",
            start.elapsed().as_secs_f64(),
            ms(physics),
            ms(cam_ci),
            ms(cam_paper),
            ms(sensors[0]),
            ms(sensors[1]),
            ms(sensors[2]),
        );
    }
}

#[test]
#[ignore = "calibration of the open-loop reorientation: --release --ignored --nocapture"]
fn search_the_best_open_loop_reorientation() {
    // The strongest expert without touch: the (ease, duration) schedule that succeeds most
    // often over episodes 0-9 of seed 99, apart from the seeds the rates are measured on.
    let arm = panda();
    let mut best = (0, 0.0, 0);
    for ease_um in [-150.0, -100.0, -60.0, -30.0, 0.0, 30.0, 60.0] {
        for steps in [100u32, 150, 200, 250] {
            let mut cfg = TasksConfig::default();
            cfg.reorientation.open_loop_ease = ease_um * 1e-6;
            cfg.reorientation.open_loop_steps = steps;
            let ok = (0..10)
                .filter(|&e| {
                    let mut ep = Episode::new(&arm, &cfg, TaskKind::Reorientation, 99, e).unwrap();
                    let mut expert = Expert::new(&ep, false);
                    while !ep.timed_out() {
                        let a = expert.act(&mut ep);
                        ep.step(&a);
                    }
                    ep.success()
                })
                .count();
            println!("ease {ease_um:6.1} um, {steps} steps: {ok}/10");
            if ok > best.0 {
                best = (ok, ease_um, steps);
            }
        }
    }
    println!("best: {:.1} um, {} steps: {}/10", best.1, best.2, best.0);
}
