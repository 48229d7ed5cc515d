//! The randomization comes from (seed, episode) alone: the same pair gives the same trajectory,
//! on any thread, and another episode gives another one.

use std::path::{Path, PathBuf};

use sim::{ProtocolConfig, Simulator, Trajectory};

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets")
        .join(name)
}

fn simulator() -> Simulator {
    Simulator::load(&asset("franka_hand.urdf"), &asset("indentors.toml")).unwrap()
}

#[test]
fn the_simulator_can_be_shared_across_threads() {
    fn shareable<T: Send + Sync>() {}
    shareable::<Simulator>();
    shareable::<Trajectory>();
}

#[test]
fn the_same_seed_and_episode_give_the_same_trajectory_on_any_thread() {
    let sim = simulator();
    let cfg = ProtocolConfig::default();
    let a = sim.simulate("cylinder", &cfg, 11, 7).unwrap();
    let b = std::thread::scope(|s| {
        s.spawn(|| sim.simulate("cylinder", &cfg, 11, 7).unwrap())
            .join()
            .unwrap()
    });
    assert_eq!(a, b);
    assert_eq!(
        serde_json::to_string(&a).unwrap(),
        serde_json::to_string(&b).unwrap()
    );
    // And it survives serialization.
    let back: Trajectory = serde_json::from_str(&serde_json::to_string(&a).unwrap()).unwrap();
    assert_eq!(back.frames.len(), a.frames.len());
    assert_eq!(back.randomization, a.randomization);
    assert_eq!(
        back.frames[30].contacts[0].normal_force,
        a.frames[30].contacts[0].normal_force
    );
}

#[test]
fn another_episode_draws_another_grasp() {
    let sim = simulator();
    let cfg = ProtocolConfig::default();
    let a = sim.simulate("square", &cfg, 11, 1).unwrap();
    let b = sim.simulate("square", &cfg, 11, 2).unwrap();
    let c = sim.simulate("square", &cfg, 12, 1).unwrap();
    assert_eq!(a.episode, 1);
    assert_eq!(a.seed, 11);
    assert_eq!(a.indentor, "square");
    for other in [&b, &c] {
        let (ra, ro) = (a.randomization, other.randomization);
        assert!(
            ra.offset != ro.offset
                && ra.rotation != ro.rotation
                && ra.grasp_force != ro.grasp_force
                && ra.lift != ro.lift
        );
        let f = |t: &Trajectory| t.frames[30].contacts[0].normal_force;
        assert!(
            (f(&a) - f(other)).abs() > 1e-3,
            "the draw reaches the physics"
        );
    }
    // The contact point follows the drawn offset (pad frame of the left pad).
    let p = a.frames[30].contacts[0].pose.translation;
    assert!(
        (p.x - a.randomization.offset[0]).abs() < 2e-4
            && (p.y - a.randomization.offset[1]).abs() < 2e-4,
        "{p:?} vs {:?}",
        a.randomization.offset
    );
}
