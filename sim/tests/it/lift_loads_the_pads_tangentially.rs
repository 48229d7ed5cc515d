//! A lift of the hand during the stable grasp shears both pads: the fixture spring holds the
//! indentor back, so it drags each pad toward the fingertips (pad +y, world down), the two
//! pads sharing the load; too much shear for the squeeze and it slides.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use sim::{Frame, Phase, ProtocolConfig, Simulator, Trajectory};

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets")
        .join(name)
}

fn grasp(indentor: &str, force: f64, lift: f64) -> (Trajectory, ProtocolConfig) {
    let sim = Simulator::load(&asset("franka_hand.urdf"), &asset("indentors.toml")).unwrap();
    let cfg = ProtocolConfig {
        force_range: [force, force],
        lift_range: [lift, lift],
        // Straight up, square to the pads, no drawn slip: the lift alone.
        pull_angle_range: [0.0, 0.0],
        tilt_range: [0.0, 0.0],
        slip_fraction: 0.0,
        ..Default::default()
    };
    (sim.simulate(indentor, &cfg, 3, 0).unwrap(), cfg)
}

/// The tangential force of pad `i` in world coordinates (N).
fn world_shear(f: &Frame, i: usize) -> Vector3<f64> {
    let [tx, ty] = f.contacts[i].tangential_force;
    f.pad_poses[i].rotation * Vector3::new(tx, ty, 0.0)
}

#[test]
fn a_lift_drags_both_pads_toward_the_fingertips_and_they_share_the_load() {
    let (tr, cfg) = grasp("large_ball", 5.0, 0.0012);
    let held = tr.phase(Phase::Stable).last().unwrap();
    let z0 = tr.frames[0].indentor_pose.translation.z;
    for i in 0..2 {
        let c = &held.contacts[i];
        assert!(
            !c.sliding,
            "pad {i} sticks at T/N = {:.2}",
            c.tangential_force[1] / c.normal_force
        );
        // Along pad +y (the finger, toward its tip), nothing across it.
        assert!(
            c.tangential_force[1] > 0.3,
            "pad {i}: {:?}",
            c.tangential_force
        );
        assert!(
            c.tangential_force[0].abs() < 0.05 * c.tangential_force[1],
            "pad {i}: {:?}",
            c.tangential_force
        );
        // Pad +y is the world's down: the lift's direction, reversed.
        let w = world_shear(held, i);
        assert!(
            w.z < 0.0 && w.xy().norm() < 0.05 * w.z.abs(),
            "pad {i} world shear {w:?}"
        );
    }
    // Shared about equally, the same way in the world (both hold the object up), while the
    // normal forces are opposite.
    let (tl, tr_) = (
        held.contacts[0].tangential_force[1],
        held.contacts[1].tangential_force[1],
    );
    assert!(
        (tl - tr_).abs() < 0.1 * (tl + tr_),
        "left {tl} N, right {tr_} N"
    );
    assert!((world_shear(held, 0) - world_shear(held, 1)).norm() < 0.1 * (tl + tr_));
    // Their sum is what the fixture spring pulls with: the indentor is in equilibrium.
    let rise = held.indentor_pose.translation.z - z0;
    assert!(rise > 0.0008, "the indentor rose {rise} m with the hand");
    let spring = cfg.physics.fixture_stiffness * rise;
    assert!(
        (tl + tr_ - spring).abs() < 0.05 * spring,
        "shear {} N, spring {spring} N",
        tl + tr_
    );
}

#[test]
fn without_a_lift_there_is_no_shear() {
    let (tr, _) = grasp("large_ball", 5.0, 0.0);
    for f in tr.phase(Phase::Stable) {
        for c in &f.contacts {
            assert!(
                c.tangential_force[0].hypot(c.tangential_force[1]) < 0.01,
                "frame {}: {:?}",
                f.index,
                c.tangential_force
            );
        }
    }
}

#[test]
fn more_shear_than_friction_can_hold_slides() {
    // 3 mm against the 1000 N/m fixture: 3 N of pull on 2 x 0.8 x 1 N of friction.
    let lift = 0.003;
    let (tr, cfg) = grasp("square", 1.0, lift);
    let stable: Vec<_> = tr.phase(Phase::Stable).collect();
    let last = stable.last().unwrap();
    for c in &last.contacts {
        assert!(c.sliding, "{c:?}");
        let t = c.tangential_force[0].hypot(c.tangential_force[1]);
        assert!(
            (t - cfg.physics.friction * c.normal_force).abs() < 0.05 * t,
            "at the Coulomb limit: {t} N"
        );
        // The contact carries the coefficient the scene slid with, for the sensor models.
        assert!(
            (c.friction - cfg.physics.friction).abs() < 1e-6,
            "contact friction {} vs the scene's {}",
            c.friction,
            cfg.physics.friction
        );
        // It slipped down the pads (pad +y) by most of the lift.
        assert!(c.slip[1] > 0.3 * lift, "slip {:?}", c.slip);
    }
    // Before the lift, nothing slides.
    assert!(
        stable[0]
            .contacts
            .iter()
            .all(|c| !c.sliding && c.slip[0].hypot(c.slip[1]) < 1e-5),
        "{:?}",
        stable[0].contacts
    );
}
