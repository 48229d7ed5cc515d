//! Sensor models: pure functions from a [`Contact`] to an [`Observation`].
//!
//! This crate owns the physics of transduction for the three sensors of the TactX paper:
//! how a rigid indentor pressed with a given force deforms each sensor's elastic skin (each
//! through its own contact stiffness), and how that deformation becomes a native signal: a
//! depth-and-shear image (Daimon), a magnetic field vector (eFlesh), a taxel grid (FlexiTac).
//! It must not know about physics engines, datasets or learning: a `Contact` is plain
//! geometry and forces in SI units, so a closed-form test contact drives a model exactly as
//! the grasp simulation does.
//!
//! Read [`Contact`] first, then [`SensorModel`].

#![warn(missing_docs)]

pub mod colormap;
pub mod contact;
pub mod daimon;
pub mod eflesh;
pub mod elastic;
pub mod error;
pub mod flexitac;
pub mod geometry;
pub mod observation;
pub mod params;
mod relief_rows;
pub mod seed;
pub mod shear;
pub mod source;
pub mod traction;
pub mod trajectory;

pub use contact::{Contact, DEFAULT_FRICTION, Grid, Relief, speed_contacts};
pub use daimon::{Daimon, DaimonParams};
pub use eflesh::{EFlesh, EFleshParams};
pub use error::ParamError;
pub use flexitac::{FlexiTac, FlexiTacParams};
pub use geometry::Shape;
pub use observation::{
    DaimonObservation, EFleshObservation, FlexiTacObservation, Observation, SensorKind,
};
pub use params::SensorParams;
pub use source::{Health, Sample, SourceError, TactileSource};
pub use trajectory::TrajectoryState;

use rand_chacha::ChaCha8Rng;

/// What every sensor model offers: a deterministic map from a contact (and an RNG for its
/// noise) to its native observation, and its own force-indentation law.
pub trait SensorModel: Send + Sync {
    /// Which sensor this models.
    fn kind(&self) -> SensorKind;

    /// The observation for `contact`, noise drawn from `rng`.
    ///
    /// For a model with memory (FlexiTac's film: hysteresis and creep) this is the reading
    /// of a sensor with no load history, as if each call were the first frame of its own
    /// trajectory: the static loading law. Trajectories that want the history use
    /// [`SensorModel::observe_step`] or [`SensorModel::observe_sequence`]; for memoryless
    /// models the three agree exactly, and they draw the same noise from `rng`.
    fn observe(&self, contact: &Contact, rng: &mut ChaCha8Rng) -> Observation;

    /// The observation for `contact` at trajectory time `time` (s), one frame of a
    /// trajectory whose load history `state` carries (see [`TrajectoryState`]); call it for
    /// every frame in order. Noise from `rng`, the same draws as [`SensorModel::observe`].
    ///
    /// The default, for memoryless models, ignores `time` and `state`.
    fn observe_step(
        &self,
        contact: &Contact,
        time: f64,
        state: &mut TrajectoryState,
        rng: &mut ChaCha8Rng,
    ) -> Observation {
        let _ = (time, state);
        self.observe(contact, rng)
    }

    /// The observations of one whole trajectory, frames given in order as (time in s,
    /// contact), on a sensor that starts with no history: [`SensorModel::observe_step`]
    /// through one fresh [`TrajectoryState`]. For memoryless models, `observe` of each frame.
    fn observe_sequence(
        &self,
        frames: &[(f64, &Contact)],
        rng: &mut ChaCha8Rng,
    ) -> Vec<Observation> {
        let mut state = TrajectoryState::new();
        frames
            .iter()
            .map(|&(time, contact)| self.observe_step(contact, time, &mut state, rng))
            .collect()
    }

    /// How far (m) the indentor of `contact` sinks into this sensor's skin under its normal
    /// force: the approach of the rigid indentor toward the undeformed surface.
    fn indentation(&self, contact: &Contact) -> f64;

    /// The normal force (N) that presses the indentor of `contact` in by `depth` (m).
    fn force_at_indentation(&self, contact: &Contact, depth: f64) -> f64;
}
