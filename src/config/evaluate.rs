//! The `[evaluate]` section: the representation metrics of Sections 4.1 to 4.3.

use anyhow::{Result, bail};
use serde::{Deserialize, Serialize};

/// The `[evaluate]` section of a preset; every field has a default.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EvalConfig {
    /// The linear probe and object classifiers.
    #[serde(default)]
    pub classifier: ClassifierConfig,
    /// t-SNE of the validation latents.
    #[serde(default)]
    pub tsne: TsneConfig,
    /// Objects of the reconstruction figure (the paper's sphere, plane and circle).
    #[serde(default = "default_recon_objects")]
    pub recon_objects: Vec<String>,
    /// Frames encoded per batch.
    #[serde(default = "default_batch")]
    pub batch: usize,
}

fn default_recon_objects() -> Vec<String> {
    ["large_ball", "plane", "circle"].map(String::from).to_vec()
}
fn default_batch() -> usize {
    256
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self {
            classifier: ClassifierConfig::default(),
            tsne: TsneConfig::default(),
            recon_objects: default_recon_objects(),
            batch: default_batch(),
        }
    }
}

impl EvalConfig {
    /// Checks the values.
    pub fn validate(&self) -> Result<()> {
        if self.batch == 0 {
            bail!("field `batch`: expected at least 1");
        }
        if !(self.classifier.alpha >= 0.0 && self.classifier.alpha.is_finite()) {
            bail!("field `classifier.alpha`: expected a finite value >= 0");
        }
        if self.classifier.max_iterations == 0 {
            bail!("field `classifier.max_iterations`: expected at least 1");
        }
        if self.tsne.points < 8 || self.tsne.epochs == 0 {
            bail!("field `tsne`: expected points >= 8 and epochs >= 1");
        }
        if !(self.tsne.perplexity >= 1.0 && self.tsne.theta > 0.0) {
            bail!("field `tsne`: expected perplexity >= 1 and theta > 0");
        }
        Ok(())
    }
}

/// Settings of the linear classifiers (multinomial logistic regression, L-BFGS).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ClassifierConfig {
    /// L2 penalty on the weights (on standardized features, summed-loss scale).
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// L-BFGS iterations at most.
    #[serde(default = "default_iterations")]
    pub max_iterations: u64,
}

fn default_alpha() -> f64 {
    1.0
}
fn default_iterations() -> u64 {
    200
}

impl Default for ClassifierConfig {
    fn default() -> Self {
        Self {
            alpha: default_alpha(),
            max_iterations: default_iterations(),
        }
    }
}

/// t-SNE settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TsneConfig {
    /// Points embedded at most (evenly spaced over the rows when there are more).
    #[serde(default = "default_points")]
    pub points: usize,
    /// Perplexity (lowered to (n - 1) / 3 for small sets, as t-SNE requires).
    #[serde(default = "default_perplexity")]
    pub perplexity: f32,
    /// Gradient-descent epochs.
    #[serde(default = "default_epochs")]
    pub epochs: usize,
    /// Barnes-Hut accuracy parameter theta.
    #[serde(default = "default_theta")]
    pub theta: f32,
}

fn default_points() -> usize {
    1500
}
fn default_perplexity() -> f32 {
    30.0
}
fn default_epochs() -> usize {
    1000
}
fn default_theta() -> f32 {
    0.5
}

impl Default for TsneConfig {
    fn default() -> Self {
        Self {
            points: default_points(),
            perplexity: default_perplexity(),
            epochs: default_epochs(),
            theta: default_theta(),
        }
    }
}
