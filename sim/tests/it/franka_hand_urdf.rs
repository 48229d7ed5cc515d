//! The Franka Hand URDF: what it declares, and that its mimic coupling moves the fingers
//! together in the simulated world.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use sim::urdf::JointKind;
use sim::{
    Gripper, GripperModel, IndentorCatalogue, PadNames, Phase, ProtocolConfig, simulate_trajectory,
};

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets")
        .join(name)
}

fn urdf_text() -> String {
    std::fs::read_to_string(asset("franka_hand.urdf")).unwrap()
}

#[test]
fn two_prismatic_fingers_of_0_to_40_mm_the_second_mimicking_the_first() {
    let model = GripperModel::load(&asset("franka_hand.urdf"), &PadNames::default()).unwrap();
    let fingers: Vec<_> = model
        .joints
        .iter()
        .filter(|j| j.kind == JointKind::Prismatic)
        .collect();
    assert_eq!(fingers.len(), 2);
    for j in &fingers {
        assert_eq!((j.lower, j.upper), (0.0, 0.04), "{}", j.name);
        assert_eq!(
            j.effort, 70.0,
            "{}: Franka's continuous grasp force",
            j.name
        );
    }
    let mimic = fingers[1].mimic.expect("panda_finger_joint2 mimics");
    assert_eq!(model.joints[mimic.joint].name, "panda_finger_joint1");
    // Opposite axes in the hand frame: the fingers move apart as q grows.
    let a0 = fingers[0].frame.rotation * fingers[0].axis.into_inner();
    let a1 = fingers[1].frame.rotation * fingers[1].axis.into_inner();
    assert!((a0 + a1).norm() < 1e-12);
    assert!((a0 - Vector3::y()).norm() < 1e-12);
}

/// Displacements of the left and right pads along the world grasp axis since frame 0.
fn pad_travel(g: &Gripper, cfg: &ProtocolConfig) -> Vec<(f64, f64)> {
    let cat = IndentorCatalogue::load(&asset("indentors.toml")).unwrap();
    let skin = sim::protocol::Skin::new(5.0e3, 0.05);
    let tr = simulate_trajectory(g, cat.get("large_ball").unwrap(), cfg, 5, 0, [skin; 2]).unwrap();
    let y0 = tr.frames[0].pad_poses.map(|p| p.translation.y);
    tr.phase(Phase::Approach)
        .map(|f| {
            (
                f.pad_poses[0].translation.y - y0[0],
                f.pad_poses[1].translation.y - y0[1],
            )
        })
        .collect()
}

#[test]
fn the_mimic_coupling_moves_the_fingers_symmetrically() {
    let g = Gripper::load(&asset("franka_hand.urdf")).unwrap();
    let cfg = ProtocolConfig::default();
    let travel = pad_travel(&g, &cfg);
    let (l, r) = *travel.last().unwrap();
    assert!(
        l > 2.5e-3,
        "left pad closed in by {l} m (approach gap 3 mm)"
    );
    for (l, r) in &travel {
        assert!(
            (l + r).abs() < 2e-6,
            "left moved {l}, right {r}: not mirror images"
        );
    }
    assert!(r < 0.0);
}

#[test]
fn a_mimic_multiplier_of_one_half_moves_the_second_finger_half_as_far() {
    // The same hand with the coupling q2 = 0.5 q1: the coupling, not a second motor, moves
    // finger 2 (mimic joints carry no motor).
    let text = urdf_text().replace(
        r#"<mimic joint="panda_finger_joint1" multiplier="1" offset="0"/>"#,
        r#"<mimic joint="panda_finger_joint1" multiplier="0.5" offset="0"/>"#,
    );
    let model =
        GripperModel::from_str(Path::new("half_mimic.urdf"), &text, &PadNames::default()).unwrap();
    let g = Gripper::from_model(model).unwrap();
    let travel = pad_travel(&g, &ProtocolConfig::default());
    let (l, r) = *travel.last().unwrap();
    assert!(l > 1e-3, "left pad moved {l} m");
    assert!(
        (r + 0.5 * l).abs() < 0.02 * l,
        "right moved {r} m for left {l} m: expected -{}",
        0.5 * l
    );
}
