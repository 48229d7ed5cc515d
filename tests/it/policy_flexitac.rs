//! Does an ACT that fits one demonstration through FlexiTac, whose film creeps under load,
//! fail it in closed loop because of what it reads? (At an earlier commit it fitted to L1
//! 0.04 and failed its replay, and passed with the creep off.) The harness replays a
//! demonstration exactly (`replay`), so a failure would be the policy's. This experiment
//! rolls the same FlexiTac policy out twice from the demonstration's episode, once on the
//! live sensor and once fed the demonstration's recorded FlexiTac frames step by step (state
//! and cameras live), and prints where each leaves the demonstration.
//!
//! At c1a5928 (2026-12-23): L1 0.668 -> 0.051; live, success in 269 steps (the
//! demonstration 241); fed the recorded frames, success in 248. Both leave the demonstration
//! by more than 0.01 rad from step 3, by up to 0.20 rad before the first touch (step 108),
//! and by up to 0.27 (live) and 0.20 (fed) while holding: the closed loop drifts from one
//! demonstration before it touches anything, so a failure of this replay says how far the
//! policy recovers from its own drift, not what its sensor reads. The earlier failure did not
//! recur.

use crate::policy_act::{assets, demos, overfit};

use sensor_models::{Observation, SensorKind};
use sim::arm::{ArmAction, PADDED_DIM};
use sim::task::{Episode, TaskKind};
use tactx::imitation::checkpoint::read_policy_meta;
use tactx::imitation::deploy::{ActPolicy, Execution};
use tactx::imitation::trainer::PolicyRun;
use tactx::policy::rollout::{Harness, Outcome, run_episode};
use tactx::policy::{Policy, StepInput};
use tactx::train::Backend;

/// The policy, its tactile input replaced by the demonstration's recorded frames.
struct Fed<'a> {
    policy: ActPolicy,
    demo: &'a dataset::episodes::EpisodeFile,
    step: usize,
}

impl Policy for Fed<'_> {
    fn name(&self) -> String {
        "fed".into()
    }
    fn reset(&mut self, episode: &Episode) {
        self.policy.reset(episode);
        self.step = 0;
    }
    fn act(&mut self, episode: &mut Episode, input: &StepInput) -> ArmAction {
        let t = self.step.min(self.demo.steps - 1);
        self.step += 1;
        let k = SensorKind::FlexiTac;
        let tactile = [(
            k,
            [
                self.demo.observation(k, 0, t),
                self.demo.observation(k, 1, t),
            ],
        )];
        self.policy.act(
            episode,
            &StepInput {
                tactile: &tactile,
                ..*input
            },
        )
    }
}

fn pressure(o: &Observation) -> f64 {
    match o {
        Observation::FlexiTac(f) => f.pressure.iter().map(|&p| p as f64).sum(),
        _ => unreachable!(),
    }
}

#[test]
#[ignore = "an experiment, about 6 minutes on 2 cores beside a training run: trains a FlexiTac ACT on one \
            demonstration; run with --ignored --nocapture"]
fn where_a_flexitac_policy_leaves_its_demonstration() {
    let dir = tempfile::tempdir().unwrap();
    let (_, demos) = demos();
    let k = SensorKind::FlexiTac;
    let run = overfit(dir.path(), k);
    let paths = tactx::assets::AssetPaths::new(assets());
    let (arm, sensors) = tactx::policy::load_assets(&paths).unwrap();
    let meta = read_policy_meta(&PolicyRun(run.clone()).policy()).unwrap();
    let view = tactx::imitation::PresetView::of(&meta.preset, &run).unwrap();
    let device = Backend::Flex.device().unwrap();
    let load = || {
        let p = PolicyRun(run.clone()).policy();
        let e = Execution::Ensemble(0.01);
        ActPolicy::load(&p, k, None, sensors.daimon.params(), e, &device).unwrap()
    };
    let observe = [k];
    let h = Harness {
        arm: &arm,
        tasks: &view.tasks,
        task: TaskKind::PickAndPlace,
        seed: view.seed,
        sensors: &sensors,
        observe: &observe,
        cameras: Some(&view.cameras),
    };
    let demo = dataset::Demos::open(demos).unwrap().episode(0).unwrap();
    let live = run_episode(&h, &mut load(), 0, true, None).unwrap();
    let mut fed = Fed {
        policy: load(),
        demo: &demo,
        step: 0,
    };
    let fed = run_episode(&h, &mut fed, 0, true, None).unwrap();
    let report = |name: &str, o: &Outcome| {
        let d = o.data.as_ref().unwrap();
        let state = |t: usize| &demo.state[t * PADDED_DIM..t * PADDED_DIM + 8];
        let gap = |t: usize| -> f32 {
            (d.state[t][..8].iter().zip(state(t)))
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f32::max)
        };
        let n = demo.steps.min(d.state.len());
        let leave = (0..n).find(|&t| gap(t) > 0.01);
        let force = demo.normal_force();
        let touched = force.iter().position(|f| f[0] > 0.5 || f[1] > 0.5);
        eprintln!(
            "{name}: success {}, {} steps (demonstration {}); first touch in the \
             demonstration at step {touched:?}; the state leaves it (> 0.01 rad or m) at step \
             {leave:?}",
            o.success, o.steps, demo.steps
        );
        for t in (0..n).step_by(10) {
            let (_, obs) = &d.obs[0];
            eprintln!(
                "  step {t:3}: state gap {:.4}, left pad sum of pressure live {:9.0} \
                 demonstration {:9.0}",
                gap(t),
                pressure(&obs[0][t]),
                pressure(&demo.observation(k, 0, t)),
            );
        }
    };
    report("live FlexiTac", &live);
    report("fed the demonstration's FlexiTac frames", &fed);
    assert!(
        live.success && fed.success,
        "the finding above no longer holds"
    );
}
