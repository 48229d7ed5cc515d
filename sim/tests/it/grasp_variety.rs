//! Grasps with the variety real grasps have: the pull that shears the pads points anywhere in
//! the pad plane, a stated fraction of grasps slides during the stable phase, flat faces meet
//! the pads slightly tilted, of two pads the stiffer skin carries the larger share of the
//! tangential load, and a twist of the hand puts each skin's own moment on its pad.

use std::f64::consts::PI;
use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use sim::protocol::Skin;
use sim::{Frame, Phase, ProtocolConfig, Simulator, Trajectory};

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets")
        .join(name)
}

fn simulator() -> Simulator {
    Simulator::load(&asset("franka_hand.urdf"), &asset("indentors.toml")).unwrap()
}

/// The tangential force the indentor puts on pad `i`, in world coordinates (N).
fn world_shear(f: &Frame, i: usize) -> Vector3<f64> {
    let [tx, ty] = f.contacts[i].tangential_force;
    f.pad_poses[i].rotation * Vector3::new(tx, ty, 0.0)
}

fn held(tr: &Trajectory) -> &Frame {
    tr.phase(Phase::Stable).last().unwrap()
}

#[test]
fn the_pull_points_anywhere_in_the_pad_plane_and_the_pads_are_dragged_along_it() {
    let sim = simulator();
    let cfg = ProtocolConfig {
        force_range: [5.0, 5.0],
        lift_range: [0.0012, 0.0012],
        slip_fraction: 0.0,
        ..Default::default()
    };
    let mut angles = Vec::new();
    for episode in 0..12 {
        let tr = sim.simulate("large_ball", &cfg, 21, episode).unwrap();
        let f = held(&tr);
        // The pull in the world: angle 0 is up (world +z), pi/2 along pad (= world) +x.
        let a = tr.randomization.pull_angle;
        let pull = Vector3::new(a.sin(), 0.0, a.cos());
        for i in 0..2 {
            let w = world_shear(f, i);
            // The fixture holds the object back: it drags each pad against the pull.
            let cos = -w.dot(&pull) / w.norm();
            assert!(
                w.norm() > 0.3 && cos > 0.95,
                "episode {episode}, pad {i}: shear {w:?} N for a pull at {:.0} deg",
                a.to_degrees()
            );
            assert!(w.y.abs() < 0.05 * w.norm(), "no shear along the grasp axis");
        }
        // The direction of the left pad's shear in its own plane.
        let [tx, ty] = f.contacts[0].tangential_force;
        angles.push(ty.atan2(tx));
    }
    // Twelve draws cover the plane: no gap between neighbouring directions over 150 degrees
    // (twelve uniform draws leave one that wide with probability about 1e-4).
    angles.sort_by(f64::total_cmp);
    let mut gaps: Vec<f64> = angles.windows(2).map(|w| w[1] - w[0]).collect();
    gaps.push(angles[0] + 2.0 * PI - angles[angles.len() - 1]);
    let widest = gaps.iter().cloned().fold(0.0, f64::max);
    eprintln!(
        "widest gap between shear directions: {:.0} deg",
        widest.to_degrees()
    );
    assert!(
        widest < 150f64.to_radians(),
        "shear directions {:?} deg leave a gap of {:.0} deg",
        angles
            .iter()
            .map(|a| a.to_degrees().round())
            .collect::<Vec<_>>(),
        widest.to_degrees()
    );
}

#[test]
fn the_stated_fraction_of_grasps_slides_in_the_stable_phase() {
    let cfg = ProtocolConfig {
        force_range: [3.0, 8.0],
        ..Default::default()
    };
    // The draw: a quarter of the grasps (400 draws: 3 standard deviations is 0.065).
    let slipping: Vec<u64> = (0..400).filter(|&e| cfg.draw(5, e).slips()).collect();
    let share = slipping.len() as f64 / 400.0;
    assert!(
        (share - cfg.slip_fraction).abs() < 0.065,
        "{share} of the grasps slip, stated {}",
        cfg.slip_fraction
    );
    let holding: Vec<u64> = (0..400).filter(|e| !slipping.contains(e)).collect();

    // The physics: a slipping grasp slides on both pads in the stable phase, by about the
    // excess it was drawn with; a holding one does not slide before the release.
    let sim = simulator();
    let k = cfg.physics.fixture_stiffness;
    for (&episode, name) in slipping.iter().zip(["large_ball", "square"]) {
        let tr = sim.simulate(name, &cfg, 5, episode).unwrap();
        let r = tr.randomization;
        let f = held(&tr);
        let excess = r.slip_excess * 2.0 * cfg.physics.friction * r.grasp_force / k;
        for (i, c) in f.contacts.iter().enumerate() {
            assert!(c.sliding, "{name} episode {episode} pad {i}: {c:?}");
            let slip = c.slip[0].hypot(c.slip[1]);
            eprintln!("{name} episode {episode} pad {i}: slid {slip:.2e} m, excess {excess:.2e} m");
            assert!(
                (slip / excess - 1.0).abs() < 0.3,
                "{name} episode {episode} pad {i}: slid {slip} m, drawn excess {excess} m"
            );
        }
    }
    for (&episode, name) in holding.iter().zip(["large_ball", "square"]) {
        let tr = sim.simulate(name, &cfg, 5, episode).unwrap();
        for f in tr.phase(Phase::Stable) {
            assert!(
                f.contacts.iter().all(|c| !c.sliding),
                "{name} episode {episode} frame {} slides: {:?}",
                f.index,
                f.contacts
            );
        }
    }
}

#[test]
fn a_stiffer_pad_carries_the_larger_share_of_the_shear() {
    let sim = simulator();
    let cfg = ProtocolConfig {
        force_range: [6.0, 6.0],
        lift_range: [0.0012, 0.0012],
        pull_angle_range: [0.0, 0.0],
        tilt_range: [0.0, 0.0],
        slip_fraction: 0.0,
        ..Default::default()
    };
    let share = |skins: [f64; 2]| {
        let tr = sim
            .simulate_with_skins("large_ball", &cfg, 3, 0, skins.map(|k| Skin::new(k, 0.05)))
            .unwrap();
        let f = held(&tr);
        let t: Vec<f64> = (0..2).map(|i| world_shear(f, i).norm()).collect();
        assert!(f.contacts.iter().all(|c| !c.sliding));
        t[1] / (t[0] + t[1])
    };
    // Skins in parallel: the right pad's share is its stiffness's share.
    let equal = share([4000.0, 4000.0]);
    assert!(
        (equal - 0.5).abs() < 0.05,
        "equal skins: right share {equal}"
    );
    let stiff = share([2000.0, 8000.0]);
    eprintln!("right share: equal skins {equal:.3}, 4x stiffer right skin {stiff:.3}");
    assert!(
        (stiff - 0.8).abs() < 0.08,
        "a 4x stiffer right skin: right share {stiff}, expected 0.8"
    );
}

#[test]
fn flat_faces_meet_the_pads_tilted_by_the_drawn_angle() {
    let sim = simulator();
    let cfg = ProtocolConfig {
        force_range: [4.0, 4.0],
        slip_fraction: 0.0,
        ..Default::default()
    };
    for episode in 0..3 {
        let tr = sim.simulate("square", &cfg, 9, episode).unwrap();
        let [tilt, _] = tr.randomization.tilt;
        assert!((1f64.to_radians()..=2f64.to_radians()).contains(&tilt));
        let c = &held(&tr).contacts[0];
        // The square's flat face, sampled across 4 mm around the contact: a wedge whose
        // slope is the tilt (relief differences along the steepest direction).
        let relief = c.relief();
        let (x0, y0) = (c.pose.translation.x, c.pose.translation.y);
        let h = 0.001;
        let gx = (relief.at(x0 + h, y0) - relief.at(x0 - h, y0)) / (2.0 * h);
        let gy = (relief.at(x0, y0 + h) - relief.at(x0, y0 - h)) / (2.0 * h);
        let slope = gx.hypot(gy);
        eprintln!(
            "episode {episode}: face slope {slope:.5}, tan(tilt) {:.5}",
            tilt.tan()
        );
        assert!(
            (slope - tilt.tan()).abs() < 0.1 * tilt.tan(),
            "episode {episode}: face slope {slope}, tilt {tilt}"
        );
    }
    // Square to the pads when the tilt range is zero.
    let flat = ProtocolConfig {
        tilt_range: [0.0, 0.0],
        ..cfg.clone()
    };
    let tr = sim.simulate("square", &flat, 9, 0).unwrap();
    let c = &held(&tr).contacts[0];
    let relief = c.relief();
    let (x0, y0) = (c.pose.translation.x, c.pose.translation.y);
    assert!((relief.at(x0 + 0.001, y0) - relief.at(x0 - 0.001, y0)).abs() < 1e-9);
}

#[test]
fn a_twist_of_the_hand_puts_each_skin_s_moment_on_its_pad_and_turns_the_indentor() {
    let sim = simulator();
    let cfg = ProtocolConfig {
        force_range: [5.0, 5.0],
        lift_range: [0.0, 0.0],
        slip_fraction: 0.0,
        twist_range: 3f64.to_radians(),
        ..Default::default()
    };
    // The twist is the last draw: every other draw is the same with or without it.
    let plain = ProtocolConfig {
        twist_range: 0.0,
        ..cfg.clone()
    };
    for e in 0..20 {
        let (a, b) = (cfg.draw(7, e), plain.draw(7, e));
        assert_eq!(sim::Randomization { twist: 0.0, ..a }, b);
        assert!(a.twist.abs() <= cfg.twist_range && b.twist == 0.0);
    }
    let skins = [Skin::new(5000.0, 0.02), Skin::new(5000.0, 0.06)];
    let tr = sim
        .simulate_with_skins("square", &cfg, 7, 1, skins)
        .unwrap();
    let twist = tr.randomization.twist;
    assert!(twist.abs() > 0.5f64.to_radians(), "drew {twist}");
    let untwisted = sim
        .simulate_with_skins("square", &plain, 7, 1, skins)
        .unwrap();
    let (f, g) = (held(&tr), held(&untwisted));
    for (i, skin) in skins.iter().enumerate() {
        let c = &f.contacts[i];
        // The pad's turn about its own normal: +twist for the left pad (normal along the
        // grasp axis), -twist for the right one; the skin resists it.
        let turn = twist * (f.pad_poses[i].rotation * Vector3::z()).y;
        assert!((turn.abs() - twist.abs()).abs() < 1e-9);
        let want = -skin.torsion * turn;
        assert!(
            (c.torque - want).abs() < 1e-12,
            "pad {i}: {} vs {want}",
            c.torque
        );
        // The indentor turned by -turn about the pad normal, against the untwisted grasp.
        let rel = c.pose.rotation * g.contacts[i].pose.rotation.inverse();
        let (axis, angle) = rel.axis_angle().unwrap();
        assert!(
            (axis.z.abs() - 1.0).abs() < 1e-6,
            "about the normal: {axis:?}"
        );
        assert!(
            (angle * axis.z + turn).abs() < 1e-6,
            "pad {i}: {angle} vs {}",
            -turn
        );
        // Nothing else changes: the same squeeze and shear.
        assert_eq!(c.normal_force, g.contacts[i].normal_force);
        assert_eq!(c.tangential_force, g.contacts[i].tangential_force);
    }
    // Opposite senses in the two pads' frames; the stiffer skin carries the larger moment.
    let [l, r] = [f.contacts[0].torque, f.contacts[1].torque];
    assert!(l * r < 0.0 && r.abs() > 2.9 * l.abs(), "{l} {r}");
    // No touch, no moment; and an untwisted grasp has none at all.
    assert!(tr.frames.iter().all(|f| {
        f.contacts
            .iter()
            .all(|c| c.is_touching() || c.torque == 0.0)
    }));
    assert!(
        untwisted
            .frames
            .iter()
            .all(|f| f.contacts.iter().all(|c| c.torque == 0.0))
    );
}
