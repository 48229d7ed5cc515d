//! A trained ACT policy as a [`Policy`] of the rollout harness, deployed with any sensor:
//! only the tactile encoder (TactX) or the contact detector (binary contact) changes with the
//! sensor, never the ACT weights.

use std::collections::VecDeque;
use std::path::Path;

use act::{Act, ActInput, TactileInput, TemporalEnsemble};
use anyhow::{Context, Result, bail};
use burn::prelude::*;
use sensor_models::SensorKind;
use sim::arm::{ArmAction, PADDED_DIM};
use sim::task::Episode;

use super::checkpoint::{PolicyMeta, check_latent_space, load_policy, weights_sha256};
use super::data::{ARM_DIM, Tactile, imagenet_chw};
use super::variant::Variant;
use crate::policy::{Policy, StepInput};
use crate::train::checkpoint::DeployedEncoder;
use crate::train::trainer::RunDir;

/// How chunks become actions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Execution {
    /// Query every step; average every prediction of the current step with weights
    /// exp(-k i), i = 0 the oldest (ACT's temporal ensembling).
    Ensemble(f64),
    /// Query every `chunk` steps and execute the chunk open loop.
    OpenLoop,
}

/// An ACT policy ready to act.
pub struct ActPolicy {
    model: Act,
    meta: PolicyMeta,
    tactile: Tactile,
    deployed: SensorKind,
    execution: Execution,
    ensemble: TemporalEnsemble,
    queue: VecDeque<Vec<f32>>,
    device: Device,
}

impl std::fmt::Debug for ActPolicy {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ActPolicy")
            .field("variant", &self.meta.variant)
            .field("trained", &self.meta.sensor)
            .field("deployed", &self.deployed)
            .finish()
    }
}

/// The tactile input of `meta`'s policy deployed with `deployed`: the deployed sensor's
/// TactX encoder from `encoders` (default: the run it was trained with) or its fitted
/// contact detector. A raw policy accepts its own sensor only; an encoder of another latent
/// space is refused.
pub fn deployment_tactile(
    meta: &PolicyMeta,
    deployed: SensorKind,
    encoders: Option<&Path>,
    daimon: &sensor_models::daimon::DaimonParams,
    device: &Device,
) -> Result<Tactile> {
    meta.variant.check_deployment(meta.sensor, deployed)?;
    Ok(match meta.variant {
        Variant::Vision => Tactile::None,
        Variant::Raw if deployed == SensorKind::Daimon => Tactile::Composite {
            params: daimon.clone(),
            size: meta.daimon_composite,
        },
        Variant::Raw => Tactile::Raw(deployed),
        Variant::Tactx => {
            let run = encoders
                .or(meta.tactx_run.as_deref())
                .context("a TactX policy needs a TactX run's encoders: give --encoders")?;
            let path = RunDir(run.to_path_buf()).encoder(deployed);
            let e = DeployedEncoder::load(&path, deployed, device)?;
            check_latent_space(meta, &path, e.latent_space.as_deref())?;
            Tactile::Latent(Box::new(e))
        }
        Variant::Contact => Tactile::Contact(
            meta.contact
                .iter()
                .find(|d| d.sensor == deployed)
                .cloned()
                .with_context(|| {
                    format!(
                        "the policy holds no {deployed} contact detector (its training \
                         demonstrations were not observed through {deployed})"
                    )
                })?,
        ),
    })
}

impl ActPolicy {
    /// Loads the policy file `path` for deployment with `deployed`.
    pub fn load(
        path: &Path,
        deployed: SensorKind,
        encoders: Option<&Path>,
        daimon: &sensor_models::daimon::DaimonParams,
        execution: Execution,
        device: &Device,
    ) -> Result<Self> {
        let (model, meta) = load_policy(path, device)?;
        let tactile = deployment_tactile(&meta, deployed, encoders, daimon, device)
            .with_context(|| format!("{}: deployed with {deployed}", path.display()))?;
        Ok(Self::new(model, meta, tactile, deployed, execution, device))
    }

    /// A policy from its parts (the network in inference mode).
    pub fn new(
        model: Act,
        meta: PolicyMeta,
        tactile: Tactile,
        deployed: SensorKind,
        execution: Execution,
        device: &Device,
    ) -> Self {
        let k = match execution {
            Execution::Ensemble(k) => k,
            Execution::OpenLoop => 0.0,
        };
        Self {
            ensemble: TemporalEnsemble::new(meta.act.chunk, ARM_DIM, k),
            model,
            meta,
            tactile,
            deployed,
            execution,
            queue: VecDeque::new(),
            device: device.clone(),
        }
    }

    /// The policy's header.
    pub fn meta(&self) -> &PolicyMeta {
        &self.meta
    }

    /// SHA-256 of the ACT weights (unchanged by the sensor it is deployed with).
    pub fn weights_sha256(&self) -> String {
        weights_sha256(&self.model)
    }

    /// The sensors the harness must observe for it (the deployed one, unless vision-only).
    pub fn observes(&self) -> Vec<SensorKind> {
        match self.meta.variant {
            Variant::Vision => Vec::new(),
            _ => vec![self.deployed],
        }
    }

    /// The predicted chunk for this step's input, denormalized: `chunk` actions of 8.
    pub fn predict(&self, input: &StepInput) -> Result<Vec<Vec<f32>>> {
        let d = &self.device;
        let cfg = &self.meta.act;
        let images = input
            .images
            .context("an ACT policy needs both cameras rendered")?;
        let (h, w) = (images[0].height as usize, images[0].width as usize);
        let mut pixels = Vec::new();
        for im in images.iter().take(cfg.cameras) {
            if (im.height as usize, im.width as usize) != (h, w) {
                bail!("the cameras render at different sizes");
            }
            pixels.extend(imagenet_chw(&im.data, h, w));
        }
        let images = Tensor::<5>::from_data(TensorData::new(pixels, [1, cfg.cameras, 3, h, w]), d);
        let state = self.meta.norm.state.normalize(&input.state[..ARM_DIM]);
        let state = Tensor::<2>::from_data(TensorData::new(state, [1, ARM_DIM]), d);
        let tactile = match self.tactile.sensor() {
            None => None,
            Some(k) => {
                let (_, [l, r]) = input
                    .tactile
                    .iter()
                    .find(|(s, _)| *s == k)
                    .with_context(|| format!("the harness did not observe {k}"))?;
                match self.tactile.vectors(&[l, r])? {
                    Some(v) => {
                        let dim = v[0].len();
                        let flat: Vec<f32> = match &self.meta.norm.tactile {
                            Some(s) => v.iter().flat_map(|x| s.normalize(x)).collect(),
                            None => v.concat(),
                        };
                        Some(TactileInput::Vectors(Tensor::<3>::from_data(
                            TensorData::new(flat, [1, 2, dim]),
                            d,
                        )))
                    }
                    None => {
                        let [th, tw] = self.meta.daimon_composite;
                        let mut flat = Vec::new();
                        for o in [l, r] {
                            let img = self.tactile.image(o).context("a Daimon composite")?;
                            flat.extend(imagenet_chw(&img, th, tw));
                        }
                        Some(TactileInput::Images(Tensor::<5>::from_data(
                            TensorData::new(flat, [1, 2, 3, th, tw]),
                            d,
                        )))
                    }
                }
            }
        };
        let out = self.model.forward(
            ActInput {
                images,
                state,
                tactile,
            },
            None,
        );
        let v: Vec<f32> = out.actions.into_data().try_to_vec().expect("f32 actions");
        Ok(v.chunks_exact(ARM_DIM)
            .map(|a| self.meta.norm.action.denormalize(a))
            .collect())
    }
}

impl Policy for ActPolicy {
    fn name(&self) -> String {
        format!("act-{}", self.meta.variant)
    }

    fn reset(&mut self, _episode: &Episode) {
        self.ensemble.reset();
        self.queue.clear();
    }

    fn act(&mut self, _episode: &mut Episode, input: &StepInput) -> ArmAction {
        // What the policy reads is checked when it is built and when the harness is set up
        // (`tactx policy eval`), so a failure here is a broken invariant.
        let a = match self.execution {
            Execution::Ensemble(_) => {
                let chunk = self.predict(input).expect("the policy's input");
                self.ensemble.push(&chunk)
            }
            Execution::OpenLoop => {
                if self.queue.is_empty() {
                    self.queue = self.predict(input).expect("the policy's input").into();
                }
                self.queue
                    .pop_front()
                    .expect("a chunk of at least one action")
            }
        };
        let mut padded = [0.0f32; PADDED_DIM];
        padded[..ARM_DIM].copy_from_slice(&a);
        ArmAction::from_padded(&padded)
    }
}
