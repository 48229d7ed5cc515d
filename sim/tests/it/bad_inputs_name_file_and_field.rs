//! Every user-input error is one line naming the file (or config) and the field, never a panic.

use std::path::{Path, PathBuf};

use sim::{Gripper, GripperModel, IndentorCatalogue, PadNames, ProtocolConfig, Simulator};

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets")
        .join(name)
}

fn urdf_text() -> String {
    std::fs::read_to_string(asset("franka_hand.urdf")).unwrap()
}

fn urdf_error(text: &str) -> String {
    let err = GripperModel::from_str(Path::new("hands/broken.urdf"), text, &PadNames::default())
        .and_then(Gripper::from_model)
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("hands/broken.urdf: "),
        "names the file: {err}"
    );
    assert!(!err.contains('\n'), "one line: {err}");
    err
}

#[test]
fn a_missing_urdf_names_its_path() {
    let err = Gripper::load(Path::new("/no/such/hand.urdf")).unwrap_err();
    assert!(err.is_unreadable());
    assert!(
        err.to_string()
            .starts_with("/no/such/hand.urdf: cannot read"),
        "{err}"
    );
}

#[test]
fn malformed_xml_is_a_parse_error() {
    let text = urdf_text();
    let err = urdf_error(&text[..text.len() / 2]);
    assert!(err.contains("malformed URDF"), "{err}");
}

#[test]
fn a_missing_pad_link_lists_the_links() {
    let err = GripperModel::load(
        &asset("franka_hand.urdf"),
        &PadNames {
            left: "left_tip".into(),
            right: "right_sensor_pad".into(),
        },
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("franka_hand.urdf") && err.contains("link \"left_tip\""),
        "{err}"
    );
    assert!(err.contains("panda_leftfinger"), "lists the links: {err}");
}

#[test]
fn a_mesh_collision_is_unsupported_geometry() {
    let text = urdf_text().replacen(
        r#"<box size="0.06 0.2 0.058"/>"#,
        r#"<mesh filename="package://franka/meshes/hand.stl"/>"#,
        1,
    );
    let err = urdf_error(&text);
    assert!(
        err.contains("link \"panda_hand\".collision[0].geometry"),
        "{err}"
    );
    assert!(err.contains("mesh"), "{err}");
}

#[test]
fn a_mimic_of_an_unknown_joint_names_the_field() {
    let text = urdf_text().replace(
        r#"<mimic joint="panda_finger_joint1""#,
        r#"<mimic joint="finger_joint9""#,
    );
    let err = urdf_error(&text);
    assert!(
        err.contains("joint \"panda_finger_joint2\".mimic.joint") && err.contains("finger_joint9"),
        "{err}"
    );
}

#[test]
fn a_joint_to_a_missing_link_names_the_field() {
    let text = urdf_text().replacen(
        r#"<child link="panda_leftfinger"/>"#,
        r#"<child link="panda_lefthand"/>"#,
        1,
    );
    let err = urdf_error(&text);
    assert!(
        err.contains("joint \"panda_finger_joint1\".child.link") && err.contains("panda_lefthand"),
        "{err}"
    );
}

#[test]
fn a_floating_joint_is_unsupported() {
    let text = urdf_text().replacen(r#"type="prismatic""#, r#"type="floating""#, 1);
    let err = urdf_error(&text);
    assert!(err.contains("joint \"panda_finger_joint1\".type"), "{err}");
}

#[test]
fn a_zero_effort_is_rejected() {
    let text = urdf_text().replacen(r#"effort="70""#, r#"effort="0""#, 1);
    let err = urdf_error(&text);
    assert!(
        err.contains("joint \"panda_finger_joint1\".limit.effort"),
        "{err}"
    );
}

#[test]
fn an_unknown_indentor_lists_the_known_ones() {
    let sim = Simulator::load(&asset("franka_hand.urdf"), &asset("indentors.toml")).unwrap();
    let err = sim
        .simulate("teapot", &ProtocolConfig::default(), 0, 0)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("indentors.toml") && err.contains("\"teapot\""),
        "{err}"
    );
    assert!(
        err.contains("small_ball") && err.contains("plane_horizontal"),
        "{err}"
    );
}

#[test]
fn a_bad_indentor_catalogue_names_the_entry_and_field() {
    let text = std::fs::read_to_string(asset("indentors.toml")).unwrap();
    let p = Path::new("lab/indentors.toml");
    let cases = [
        (
            text.replacen("radius = 0.004", "radius = 0.0", 1),
            "indentor[0] (\"small_ball\").shape",
        ),
        (
            text.replacen("contact_class = \"area\"", "contact_class = \"blob\"", 1),
            "blob",
        ),
        (
            text.replacen("mass = 0.05", "mass = -0.05", 1),
            "indentor[1] (\"large_ball\").mass",
        ),
        (
            text.replacen("name = \"ellipse\"", "name = \"small_ball\"", 1),
            "indentor[2] (\"small_ball\").name",
        ),
        (
            text.replacen("orientation_rpy = [", "orientation = [", 1),
            "orientation",
        ),
        (
            text.replacen("inner_radius = 0.0055", "inner_radius = 0.0075", 1),
            "indentor[5] (\"circle\").shape",
        ),
    ];
    for (bad, needle) in cases {
        let err = IndentorCatalogue::from_str(p, &bad)
            .unwrap_err()
            .to_string();
        assert!(err.starts_with("lab/indentors.toml: "), "{err}");
        assert!(err.contains(needle), "expected {needle:?} in: {err}");
        assert!(!err.contains('\n'), "one line: {err}");
    }
}

#[test]
fn a_bad_protocol_config_names_the_field() {
    let err = toml::from_str::<ProtocolConfig>("[physics]\nfricton = 0.5\n")
        .unwrap_err()
        .to_string();
    assert!(err.contains("fricton"), "{err}");
    let cfg: ProtocolConfig = toml::from_str("lift_range = [0.002, 0.001]\n").unwrap();
    let err = cfg.validate().unwrap_err().to_string();
    assert!(err.starts_with("protocol config: lift_range"), "{err}");
    // A force above the URDF's effort limit is refused before simulating.
    let sim = Simulator::load(&asset("franka_hand.urdf"), &asset("indentors.toml")).unwrap();
    let cfg: ProtocolConfig = toml::from_str("force_range = [80.0, 90.0]\n").unwrap();
    let err = sim
        .simulate("small_ball", &cfg, 0, 0)
        .unwrap_err()
        .to_string();
    assert!(err.contains("force_range") && err.contains("70 N"), "{err}");
}
