//! The policy stage's harness: what a policy sees and does each control step ([`Policy`]),
//! closed-loop episodes of a task observed through every sensor ([`rollout`]), and the
//! demonstrations written from them ([`demos`]).
//!
//! One simulated episode is observed by all three sensor models at once (each finger's
//! contact through Daimon, eFlesh and FlexiTac, each with its own noise stream), so every
//! demonstration exists for D, E and F: the paper recorded separate demonstrations per
//! sensor on hardware; here they are paired, which lets a transfer study compare sensors on
//! identical physical episodes.

pub mod demos;
#[cfg(feature = "rerun")]
pub mod record;
pub mod rollout;
#[cfg(feature = "rerun")]
pub mod view;

use sensor_models::{Observation, SensorKind};
use sim::arm::ArmAction;
use sim::task::{Episode, Expert};

/// What a policy sees at one control step besides the privileged episode (which only the
/// scripted experts read).
#[derive(Debug, Clone, Copy)]
pub struct StepInput<'a> {
    /// The padded state (7 joint positions, the opening, zeros).
    pub state: &'a [f32; sim::arm::PADDED_DIM],
    /// Per sensor observed, both fingers' observations (left, right).
    pub tactile: &'a [(SensorKind, [Observation; 2])],
    /// `cam0` and `cam1`, when the harness renders them.
    pub images: Option<&'a [sim::camera::RgbImage; 2]>,
}

/// A closed-loop controller: one action per control step.
pub trait Policy {
    /// Its name in summaries and manifests.
    fn name(&self) -> String;
    /// Prepares for a new episode.
    fn reset(&mut self, episode: &Episode);
    /// The action to take now. `episode` is the privileged simulation state: learned policies
    /// must not read it (they see `input` only); scripted experts plan with it.
    fn act(&mut self, episode: &mut Episode, input: &StepInput) -> ArmAction;
    /// What it is doing, for logs and the viewer (empty if it cannot say).
    fn phase(&self) -> &str {
        ""
    }
}

/// The scripted expert as a [`Policy`], with or without touch.
#[derive(Debug, Clone)]
pub struct ExpertPolicy {
    tactile: bool,
    expert: Option<Expert>,
}

impl ExpertPolicy {
    /// The expert that reads the pads' imprints (`tactile`) or not.
    pub fn new(tactile: bool) -> Self {
        Self {
            tactile,
            expert: None,
        }
    }
}

impl Policy for ExpertPolicy {
    fn name(&self) -> String {
        policy_name(self.tactile).into()
    }

    fn reset(&mut self, episode: &Episode) {
        self.expert = Some(Expert::new(episode, self.tactile));
    }

    fn act(&mut self, episode: &mut Episode, _input: &StepInput) -> ArmAction {
        self.expert.as_mut().expect("reset before act").act(episode)
    }
}

/// The robot (the arm with the hand) and the three sensor models of an assets folder.
pub fn load_assets(
    assets: &crate::assets::AssetPaths,
) -> anyhow::Result<(sim::arm::PandaArm, crate::sensors::SensorSet)> {
    let arm = sim::arm::PandaArm::load(&assets.arm(), &assets.gripper())?;
    Ok((arm, crate::sensors::SensorSet::load(&assets.sensors())?))
}

/// The policy names `tactx rollout --policy` accepts.
pub const POLICIES: [&str; 2] = ["expert", "expert-no-touch"];

fn policy_name(tactile: bool) -> &'static str {
    if tactile { POLICIES[0] } else { POLICIES[1] }
}

/// The policy named `name`; the error lists the known ones.
pub fn policy_by_name(name: &str) -> anyhow::Result<Box<dyn Policy + Send>> {
    match name {
        "expert" => Ok(Box::new(ExpertPolicy::new(true))),
        "expert-no-touch" => Ok(Box::new(ExpertPolicy::new(false))),
        _ => anyhow::bail!(
            "--policy: unknown policy \"{name}\"; known: {}",
            POLICIES.join(", ")
        ),
    }
}
