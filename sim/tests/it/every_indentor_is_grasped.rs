//! Each of the ten indentors is grasped: through the stable grasp both pads touch it with equal
//! and opposite normal forces at the commanded force; before contact and after withdrawal
//! neither does.

use std::path::{Path, PathBuf};

use nalgebra::Vector3;
use sim::{Phase, ProtocolConfig, Simulator};

fn asset(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../assets")
        .join(name)
}

#[test]
fn every_indentor_is_held_with_balanced_forces_at_the_target() {
    let sim = Simulator::load(&asset("franka_hand.urdf"), &asset("indentors.toml")).unwrap();
    let cfg = ProtocolConfig::default();
    let names: Vec<String> = sim.catalogue().names().map(String::from).collect();
    assert_eq!(names.len(), 10);
    for (i, name) in names.iter().enumerate() {
        for episode in [i as u64, 100 + i as u64] {
            let tr = sim.simulate(name, &cfg, 2024, episode).unwrap();
            let ctx = format!("{name} episode {episode} ({:?})", tr.randomization);
            assert_eq!(tr.frames.len(), 54);
            let target = tr.randomization.grasp_force;

            let stable: Vec<_> = tr.phase(Phase::Stable).collect();
            assert_eq!(stable.len(), cfg.phases.stable);
            for f in &stable {
                let [l, r] = &f.contacts;
                assert!(
                    l.is_touching() && r.is_touching(),
                    "{ctx}: frame {} lost a pad",
                    f.index
                );
                let mean = 0.5 * (l.normal_force + r.normal_force);
                assert!(
                    (l.normal_force - r.normal_force).abs() < 0.03 * mean,
                    "{ctx}: frame {}: L {} R {}",
                    f.index,
                    l.normal_force,
                    r.normal_force
                );
                assert!(
                    (mean - target).abs() < 0.05 * target,
                    "{ctx}: frame {}: {mean} N for {target} N",
                    f.index
                );
                assert_eq!(f.grasp_force, target);
                // Equal and opposite in the world: each pad's normal force acts along -z_pad.
                let wl = f.pad_poses[0].rotation * Vector3::new(0.0, 0.0, -l.normal_force);
                let wr = f.pad_poses[1].rotation * Vector3::new(0.0, 0.0, -r.normal_force);
                assert!(
                    (wl + wr).norm() < 0.03 * mean,
                    "{ctx}: world forces {wl:?} {wr:?}"
                );
                // The pose puts the indentor where it is: within the pad plane's reach.
                assert!(
                    l.pose.translation.vector.xy().norm() < 0.012,
                    "{ctx}: {:?}",
                    l.pose.translation
                );
            }

            let approach: Vec<_> = tr.phase(Phase::Approach).collect();
            assert!(
                approach
                    .iter()
                    .all(|f| f.contacts.iter().all(|c| !c.is_touching())),
                "{ctx}: touched during approach"
            );
            assert!(
                approach.windows(2).all(|w| w[1].opening < w[0].opening),
                "{ctx}: the approach closes the fingers"
            );
            let last = tr.frames.last().unwrap();
            assert_eq!(last.phase, Phase::Withdraw);
            assert!(
                last.contacts
                    .iter()
                    .all(|c| !c.is_touching() && c.normal_force == 0.0),
                "{ctx}: still touching after withdraw"
            );
            assert!(
                last.opening > tr.frames[0].opening - 1e-4,
                "{ctx}: withdrawn to the start opening"
            );
            // The hovering indentor's pose is still reported.
            assert!(
                last.contacts[0].pose.translation.z > 0.0,
                "{ctx}: indentor in front of the pad"
            );
        }
    }
}
