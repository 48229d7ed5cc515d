//! The Franka Panda arm with the hand: its URDF against Franka's published tables, forward
//! kinematics against the modified DH table, inverse kinematics round trips, and the rapier arm
//! under its position servos with gravity on.

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use sim::arm::{
    ARM_DOF, ArmAction, ArmConfig, ArmSim, ArmState, CONTROL_HZ, EndEffector, IkParams,
    PHYSICS_STEPS_PER_CONTROL, PandaArm, READY,
};

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets")
        .join(name)
}

fn panda() -> PandaArm {
    PandaArm::load(&asset("franka_panda.urdf"), &asset("franka_hand.urdf")).unwrap()
}

/// Franka's "Limits for Panda" (FCI docs, "Robot and interface specifications").
const Q_MIN: [f64; 7] = [
    -2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973,
];
const Q_MAX: [f64; 7] = [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973];
const DQ_MAX: [f64; 7] = [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61];
const TAU_MAX: [f64; 7] = [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0];

#[test]
fn the_urdf_declares_franka_s_joint_limits() {
    let k = panda();
    let k = k.kinematics();
    assert_eq!(k.lower(), Q_MIN);
    assert_eq!(k.upper(), Q_MAX);
    assert_eq!(k.velocity_limits(), DQ_MAX);
    assert_eq!(k.torque_limits(), TAU_MAX);
}

/// The flange pose from the modified (Craig) DH table of Franka's FCI docs, written
/// independently of the URDF: T_i = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(q_i) TransZ(d_i),
/// then TransZ(0.107).
fn dh_flange(q: &[f64; 7]) -> Isometry3<f64> {
    let a = [0.0, 0.0, 0.0, 0.0825, -0.0825, 0.0, 0.088];
    let d = [0.333, 0.0, 0.316, 0.0, 0.384, 0.0, 0.0];
    let alpha = [
        0.0, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2, -FRAC_PI_2, FRAC_PI_2, FRAC_PI_2,
    ];
    let rx = |t: f64| UnitQuaternion::from_axis_angle(&Vector3::x_axis(), t);
    let rz = |t: f64| UnitQuaternion::from_axis_angle(&Vector3::z_axis(), t);
    let mut t = Isometry3::identity();
    for i in 0..7 {
        t = t
            * Isometry3::from_parts(Translation3::identity(), rx(alpha[i]))
            * Isometry3::translation(a[i], 0.0, 0.0)
            * Isometry3::from_parts(Translation3::identity(), rz(q[i]))
            * Isometry3::translation(0.0, 0.0, d[i]);
    }
    t * Isometry3::translation(0.0, 0.0, 0.107)
}

fn assert_pose_near(a: &Isometry3<f64>, b: &Isometry3<f64>, pos: f64, rot: f64, what: &str) {
    let dp = (a.translation.vector - b.translation.vector).norm();
    let dr = a.rotation.angle_to(&b.rotation);
    assert!(
        dp <= pos && dr <= rot,
        "{what}: {dp:.3e} m, {dr:.3e} rad apart\n{a}\n{b}"
    );
}

#[test]
fn fk_matches_the_modified_dh_table_at_zero_ready_and_random_q() {
    let p = panda();
    let k = p.kinematics();
    // q = 0: the flange straight above the base, 0.088 m forward, pointing down.
    let zero = k.flange(&[0.0; 7]);
    assert!((zero.translation.vector - Vector3::new(0.088, 0.0, 0.926)).norm() < 1e-12);
    assert!((zero.rotation * Vector3::z() + Vector3::z()).norm() < 1e-12);
    assert_pose_near(&zero, &dh_flange(&[0.0; 7]), 1e-12, 1e-12, "q = 0");
    // Ready: the flange 0.307 m forward, 0.59 m up, pointing down.
    let ready = k.flange(&READY);
    let expected = dh_flange(&READY);
    assert_pose_near(&ready, &expected, 1e-12, 1e-12, "ready");
    assert!(
        (ready.translation.vector - Vector3::new(0.30689, 0.0, 0.59028)).norm() < 1e-5,
        "{}",
        ready.translation.vector
    );
    assert!((ready.rotation * Vector3::z() + Vector3::z()).norm() < 1e-12);
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for _ in 0..50 {
        let q: [f64; 7] = std::array::from_fn(|i| rng.random_range(Q_MIN[i]..=Q_MAX[i]));
        assert_pose_near(&k.flange(&q), &dh_flange(&q), 1e-12, 1e-12, "random q");
    }
    // The hand hangs 45 degrees turned on the flange, the TCP between the pads in front of it.
    let hand = k.fk(&READY, EndEffector::Hand);
    let tcp = k.tcp(&READY);
    let turned = ready.rotation.inverse() * hand.rotation;
    assert!((turned.scaled_axis() - Vector3::new(0.0, 0.0, -FRAC_PI_4)).norm() < 1e-12);
    let reach = hand.inverse() * tcp;
    assert!((reach.translation.vector - Vector3::new(0.0, 0.0, 0.0964)).norm() < 1e-12);
}

#[test]
fn ik_round_trips_100_seeded_random_reachable_poses_within_the_limits() {
    let p = panda();
    let k = p.kinematics();
    let params = IkParams::default();
    let mut rng = ChaCha8Rng::seed_from_u64(14);
    let mut iterations = Vec::new();
    for n in 0..100 {
        let q: [f64; 7] = std::array::from_fn(|i| rng.random_range(Q_MIN[i]..=Q_MAX[i]));
        let target = k.tcp(&q);
        // Seeded from a configuration nearby, as a scripted expert seeds from the current q.
        let seed: [f64; 7] = std::array::from_fn(|i| q[i] + rng.random_range(-0.3..=0.3));
        let sol = k
            .ik(&target, EndEffector::Tcp, &seed, &params)
            .unwrap_or_else(|e| panic!("pose {n}: {e}"));
        assert!(k.within_limits(&sol.q), "pose {n}: {:?}", sol.q);
        assert_pose_near(&k.tcp(&sol.q), &target, 1e-4, 1e-3, &format!("pose {n}"));
        iterations.push(sol.iterations);
    }
    iterations.sort();
    eprintln!(
        "IK iterations: median {}, max {}",
        iterations[50], iterations[99]
    );
}

/// Grasp poses over a table in front of the robot: TCP 0.35-0.65 m forward, +-0.25 m aside,
/// 0.05-0.35 m above the base, the hand pointing down, any yaw within +-90 degrees.
fn tabletop_pose(rng: &mut ChaCha8Rng) -> Isometry3<f64> {
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), PI);
    let yaw = UnitQuaternion::from_axis_angle(
        &Vector3::z_axis(),
        rng.random_range(-FRAC_PI_2..FRAC_PI_2),
    );
    Isometry3::from_parts(
        Translation3::new(
            rng.random_range(0.35..0.65),
            rng.random_range(-0.25..0.25),
            rng.random_range(0.05..0.35),
        ),
        yaw * down,
    )
}

#[test]
fn ik_from_the_ready_pose_reaches_tabletop_grasp_poses() {
    let p = panda();
    let k = p.kinematics();
    let mut rng = ChaCha8Rng::seed_from_u64(30);
    for n in 0..100 {
        let target = tabletop_pose(&mut rng);
        let sol = k
            .ik(&target, EndEffector::Tcp, &READY, &IkParams::default())
            .unwrap_or_else(|e| panic!("pose {n} {}: {e}", target.translation.vector));
        assert!(k.within_limits(&sol.q));
        assert_pose_near(&k.tcp(&sol.q), &target, 1e-4, 1e-3, &format!("pose {n}"));
    }
}

fn sim_at(q: [f64; 7], cfg: &ArmConfig) -> ArmSim {
    let p = panda();
    let start = ArmState { q, opening: 0.06 };
    ArmSim::new(&p, &Isometry3::identity(), &start, cfg).unwrap()
}

fn max_abs_diff(a: &[f64; 7], b: &[f64; 7]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn the_control_rate_is_30_hz_with_20_physics_steps_each() {
    let sim = sim_at(READY, &ArmConfig::default());
    assert_eq!(CONTROL_HZ, 30.0);
    assert_eq!(sim.physics_steps_per_control(), PHYSICS_STEPS_PER_CONTROL);
    assert!((sim.dt() - 1.0 / 600.0).abs() < 1e-9);
}

#[test]
fn the_arm_holds_the_ready_pose_under_gravity() {
    let mut sim = sim_at(READY, &ArmConfig::default());
    let hold = ArmAction {
        q_target: READY,
        gripper: 0.06,
    };
    let mut worst: f64 = 0.0;
    for _ in 0..30 {
        sim.step(&hold);
        worst = worst.max(max_abs_diff(&sim.state().q, &READY));
    }
    eprintln!("largest joint deviation holding ready for 1 s: {worst:.2e} rad");
    assert!(worst < 1e-3, "{worst} rad");
}

#[test]
fn without_gravity_compensation_the_arm_sags_by_its_gravity_torque_over_the_stiffness() {
    // Gravity is really on: with the model's compensation off, the servos hold the arm only by
    // their stiffness, and settle at q - q_target = -tau_g / k (tau_g at the ready pose).
    let cfg = ArmConfig {
        gravity_compensation: false,
        ..ArmConfig::default()
    };
    let mut sim = sim_at(READY, &cfg);
    let hold = ArmAction {
        q_target: READY,
        gripper: 0.06,
    };
    for _ in 0..60 {
        sim.step(&hold);
    }
    let p = sim.arm().clone();
    let positions = p.joint_positions(&ArmState {
        q: READY,
        opening: 0.06,
    });
    let tau = p.gravity_torques(&positions, &Vector3::new(0.0, 0.0, -9.81));
    let q = sim.state().q;
    // Joint 4 (the elbow) carries the largest gravity torque at the ready pose.
    assert!(tau[3].abs() > 10.0, "tau_g = {tau:?}");
    for i in [1, 3] {
        let sag = q[i] - READY[i];
        let expected = tau[i] / cfg.stiffness[i];
        assert!(
            (sag - expected).abs() < 0.05 * expected.abs() + 1e-4,
            "joint {}: sagged {sag:.5} rad, expected {expected:.5} (tau_g {:.2} N m)",
            i + 1,
            tau[i]
        );
    }
}

/// A configuration 0.2-0.59 rad from the ready pose on every joint.
const GOAL: [f64; 7] = [0.4, -0.2, -0.3, -1.9, 0.5, 2.0, 0.2];

#[test]
fn the_arm_tracks_a_step_to_a_target_configuration_within_a_second() {
    // The whole target at once: the setpoints ramp there at the velocity and acceleration
    // limits (joint 2, the slowest, needs ~0.6 s), the servos follow, the hand attached and
    // gravity on.
    let mut sim = sim_at(READY, &ArmConfig::default());
    let action = ArmAction {
        q_target: GOAL,
        gripper: 0.06,
    };
    let vmax = sim.arm().kinematics().velocity_limits();
    let mut fastest = [0.0f64; 7];
    for _ in 0..30 {
        sim.step(&action);
        let v = sim.joint_velocities();
        for i in 0..ARM_DOF {
            fastest[i] = fastest[i].max(v[i].abs() / vmax[i]);
        }
    }
    let state = sim.state();
    let err = max_abs_diff(&state.q, &GOAL);
    let tcp_err = (sim.pose(EndEffector::Tcp).translation.vector
        - sim.arm().kinematics().tcp(&GOAL).translation.vector)
        .norm();
    eprintln!(
        "step, after 1 s: joint error {err:.2e} rad, TCP {tcp_err:.2e} m; \
         peak speed / limit {fastest:.2?}"
    );
    assert!(err < 1e-4, "joint error {err} rad: {:?}", state.q);
    assert!(tcp_err < 2e-4, "TCP {tcp_err} m from the goal");
    // The servos lag the setpoints while they accelerate and catch up after: a few percent
    // over the setpoints' speed (which is at the limit here).
    assert!(
        fastest.iter().all(|&f| f < 1.2),
        "a joint ran well past its velocity limit: {fastest:?}"
    );
    assert!(sim.arm().kinematics().within_limits(&state.q));
}

#[test]
fn the_arm_follows_a_smooth_teleoperation_stream_within_its_velocity_limits() {
    // A leader arm's stream: a minimum-jerk move from ready to the goal in 1 s, one target per
    // control step (peak speed 1.875 x 0.59 rad/s on joint 2 and 7), then held.
    let mut sim = sim_at(READY, &ArmConfig::default());
    let vmax = sim.arm().kinematics().velocity_limits();
    let steps = 30;
    let mut worst_lag: f64 = 0.0;
    let mut fastest: f64 = 0.0;
    for k in 1..=steps + 15 {
        let s = (k as f64 / steps as f64).min(1.0);
        let blend = s * s * s * (10.0 - 15.0 * s + 6.0 * s * s);
        let q_target: [f64; 7] = std::array::from_fn(|i| READY[i] + (GOAL[i] - READY[i]) * blend);
        sim.step(&ArmAction {
            q_target,
            gripper: 0.06,
        });
        worst_lag = worst_lag.max(max_abs_diff(&sim.state().q, &q_target));
        let v = sim.joint_velocities();
        fastest = (0..ARM_DOF)
            .map(|i| v[i].abs() / vmax[i])
            .fold(fastest, f64::max);
    }
    let err = max_abs_diff(&sim.state().q, &GOAL);
    eprintln!(
        "stream: largest lag behind the target {worst_lag:.2e} rad, peak speed / limit \
         {fastest:.2}, final error {err:.2e} rad"
    );
    assert!(worst_lag < 0.01, "lagged {worst_lag} rad behind the stream");
    assert!(fastest < 1.0, "peak speed {fastest} x the limit");
    assert!(err < 1e-4, "final error {err} rad");
}

#[test]
fn the_simulated_hand_is_where_forward_kinematics_puts_it() {
    let base = Isometry3::from_parts(
        Translation3::new(0.1, -0.2, 0.75),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 0.3),
    );
    let p = panda();
    let q = [0.3, -0.4, 0.2, -2.2, 0.3, 1.8, 0.9];
    let sim = ArmSim::new(
        &p,
        &base,
        &ArmState { q, opening: 0.05 },
        &ArmConfig::default(),
    )
    .unwrap();
    let s = sim.state();
    assert!(max_abs_diff(&s.q, &q) < 1e-6);
    assert!((s.opening - 0.05).abs() < 1e-5, "{}", s.opening);
    for ee in [EndEffector::Flange, EndEffector::Tcp] {
        assert_pose_near(
            &sim.pose(ee),
            &(base * p.kinematics().fk(&q, ee)),
            2e-6,
            2e-5,
            &format!("{ee:?}"),
        );
    }
}

#[test]
fn the_fingers_close_to_the_commanded_opening() {
    let mut sim = sim_at(READY, &ArmConfig::default());
    let action = ArmAction {
        q_target: READY,
        gripper: 0.02,
    };
    for _ in 0..30 {
        sim.step(&action);
    }
    let opening = sim.state().opening;
    assert!((opening - 0.02).abs() < 5e-4, "opening {opening} m");
    // Out-of-range commands are clamped: fully open is 82 mm.
    for _ in 0..30 {
        sim.step(&ArmAction {
            q_target: READY,
            gripper: 1.0,
        });
    }
    let opening = sim.state().opening;
    assert!((opening - 0.082).abs() < 5e-4, "opening {opening} m");
}

#[test]
fn targets_beyond_the_limits_are_clamped() {
    let mut sim = sim_at(READY, &ArmConfig::default());
    let mut target = READY;
    target[3] = 0.5; // joint 4 must stay below -0.0698
    target[0] = 4.0;
    for _ in 0..60 {
        sim.step(&ArmAction {
            q_target: target,
            gripper: 0.06,
        });
    }
    let q = sim.state().q;
    assert!(q[3] <= Q_MAX[3] + 2e-3, "joint 4 at {}", q[3]);
    assert!(q[0] <= Q_MAX[0] + 2e-3, "joint 1 at {}", q[0]);
    assert!(
        (q[3] - Q_MAX[3]).abs() < 2e-3 && (q[0] - Q_MAX[0]).abs() < 2e-3,
        "{q:?}"
    );
}

/// Speed is measured, not asserted: run with
/// `cargo test --release -p sim --test it franka_panda_arm -- --ignored --nocapture`.
#[test]
#[ignore = "timing; run in release with --ignored --nocapture"]
fn time_one_control_step() {
    for gravity_compensation in [true, false] {
        let cfg = ArmConfig {
            gravity_compensation,
            ..ArmConfig::default()
        };
        let mut sim = sim_at(READY, &cfg);
        let n = 300;
        let t0 = std::time::Instant::now();
        for k in 0..n {
            let q_target = if (k / 30) % 2 == 0 { GOAL } else { READY };
            sim.step(&ArmAction {
                q_target,
                gripper: 0.04,
            });
        }
        let per = t0.elapsed().as_secs_f64() / n as f64;
        eprintln!(
            "one control step ({} physics steps, gravity compensation {gravity_compensation}): \
             {:.3} ms ({:.1}x real time)",
            sim.physics_steps_per_control(),
            per * 1e3,
            (1.0 / CONTROL_HZ) / per
        );
    }
}
