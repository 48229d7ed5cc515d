//! The protocol's schedule, draws and validation.

use super::*;

#[test]
fn default_config_is_valid_and_has_54_frames_at_30_hz() {
    let cfg = ProtocolConfig::default();
    cfg.validate().unwrap();
    assert_eq!(cfg.phases.total(), 54);
    let (n, dt) = cfg.step_timing();
    assert_eq!(n, 20);
    assert!((dt * n as f64 - 1.0 / 30.0).abs() < 1e-15);
}

#[test]
fn draws_depend_on_episode_and_repeat_for_the_same_seed_and_episode() {
    let cfg = ProtocolConfig::default();
    let a = cfg.draw(7, 3);
    assert_eq!(a, cfg.draw(7, 3));
    assert_ne!(a, cfg.draw(7, 4));
    assert_ne!(a, cfg.draw(8, 3));
    // Within range.
    for e in 0..200 {
        let r = cfg.draw(1, e);
        assert!(r.offset[0].abs() <= 0.006 && r.offset[1].abs() <= 0.006);
        assert!(r.rotation.abs() <= cfg.rotation_range);
        assert!((1.0..=8.0).contains(&r.grasp_force));
        assert!((0.0..=0.0015).contains(&r.lift));
    }
}

#[test]
fn bad_configs_name_their_field() {
    let c = ProtocolConfig {
        force_range: [5.0, 2.0],
        ..Default::default()
    };
    assert!(
        c.validate()
            .unwrap_err()
            .to_string()
            .contains("force_range")
    );
    let mut c = ProtocolConfig::default();
    c.physics.dt = -1.0;
    assert!(c.validate().unwrap_err().to_string().contains("physics.dt"));
    let mut c = ProtocolConfig::default();
    c.phases.stable = 0;
    assert!(
        c.validate()
            .unwrap_err()
            .to_string()
            .contains("phases.stable")
    );
    let bad: Result<ProtocolConfig, _> = toml::from_str("frame_rat = 30.0");
    assert!(bad.unwrap_err().to_string().contains("frame_rat"));
}

#[test]
fn the_script_is_continuous_across_phases() {
    let s = Script {
        t: [0.3, 0.6, 1.2, 1.5],
        end: 1.7,
        q_start: 0.01,
        q_touch: 0.007,
        q_closed: 0.0,
        force: 5.0,
        lift: 0.001,
        twist: 0.05,
        effort: 70.0,
    };
    let eps = 1e-9;
    for &t in &s.t {
        let (a, b) = (s.at(t - eps, Some(0.006)), s.at(t + eps, Some(0.006)));
        assert!(
            (a.grasp_force - b.grasp_force).abs() < 1e-6,
            "force jumps at {t}"
        );
        assert!((a.lift - b.lift).abs() < 1e-6, "lift jumps at {t}");
        assert!(
            (s.twist_at(t - eps) - s.twist_at(t + eps)).abs() < 1e-6,
            "twist jumps at {t}"
        );
    }
    assert!(
        (s.at(0.3 - eps, None).grip - 0.007).abs() < 1e-6,
        "approach ends touching"
    );
    assert_eq!(
        s.at(1.0, None).lift,
        0.001,
        "lift reached within the stable phase"
    );
    assert!(
        (s.at(1.7, Some(0.006)).grip - 0.01).abs() < 1e-12,
        "withdraw ends open"
    );
}
