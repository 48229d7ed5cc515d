//! A demonstration's own actions, replayed open loop through the rollout harness from the
//! same episode, reproduce it exactly: the same states, the same observations through every
//! sensor (FlexiTac's creeping film included), the same success. A policy that fits a
//! demonstration and still fails it in closed loop therefore fails for what it does, not
//! because the harness shows it another episode.

use crate::policy_act::assets;

use sensor_models::SensorKind;
use sim::arm::ArmAction;
use sim::task::{Episode, TaskKind};
use tactx::policy::rollout::{Harness, run_episode};
use tactx::policy::{ExpertPolicy, Policy, StepInput};

/// The expert, keeping every action it takes at full precision.
struct Keep {
    expert: ExpertPolicy,
    actions: Vec<ArmAction>,
}

impl Policy for Keep {
    fn name(&self) -> String {
        self.expert.name()
    }
    fn reset(&mut self, episode: &Episode) {
        self.expert.reset(episode);
    }
    fn act(&mut self, episode: &mut Episode, input: &StepInput) -> ArmAction {
        let a = self.expert.act(episode, input);
        self.actions.push(a);
        a
    }
}

/// Plays back actions, one a control step.
struct Replay {
    actions: Vec<ArmAction>,
    step: usize,
}

impl Policy for Replay {
    fn name(&self) -> String {
        "replay".into()
    }
    fn reset(&mut self, _: &Episode) {
        self.step = 0;
    }
    fn act(&mut self, _: &mut Episode, _: &StepInput) -> ArmAction {
        let a = self.actions[self.step.min(self.actions.len() - 1)];
        self.step += 1;
        a
    }
}

#[test]
fn a_demonstrations_actions_replayed_open_loop_reproduce_it_through_every_sensor() {
    let paths = tactx::assets::AssetPaths::new(assets());
    let (arm, sensors) = tactx::policy::load_assets(&paths).unwrap();
    let tasks = sim::task::TasksConfig::default();
    let observe = [SensorKind::EFlesh, SensorKind::FlexiTac];
    let h = Harness {
        arm: &arm,
        tasks: &tasks,
        task: TaskKind::PickAndPlace,
        seed: 5,
        sensors: &sensors,
        observe: &observe,
        cameras: None,
    };
    let mut expert = Keep {
        expert: ExpertPolicy::new(true),
        actions: Vec::new(),
    };
    let demo = run_episode(&h, &mut expert, 0, true, None).unwrap();
    assert!(
        demo.success,
        "the expert failed episode 0 ({} steps)",
        demo.steps
    );
    let d = demo.data.unwrap();
    let mut replay = Replay {
        actions: expert.actions,
        step: 0,
    };
    let again = run_episode(&h, &mut replay, 0, true, None).unwrap();
    let r = again.data.unwrap();
    assert_eq!(
        again.steps, demo.steps,
        "the replay ran another number of steps"
    );
    assert!(again.success, "the replay failed");
    for (t, (a, b)) in d.state.iter().zip(&r.state).enumerate() {
        assert_eq!(a, b, "the state differs at step {t}");
    }
    // FlexiTac's film must have been loaded long enough for its creep to show.
    let loaded = d.normal_force.iter().filter(|f| f[0] > 0.5).count();
    assert!(loaded > 30, "only {loaded} steps in contact");
    for ((kind, a), (_, b)) in d.obs.iter().zip(&r.obs) {
        for side in 0..2 {
            for (t, (x, y)) in a[side].iter().zip(&b[side]).enumerate() {
                assert_eq!(x, y, "{kind:?} finger {side} differs at step {t}");
            }
        }
    }
}
