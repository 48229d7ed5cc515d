//! `tactx emulate`: the simulator behind a real device's wire format. Grasp trajectories of
//! the chosen indentors are simulated at the device's frame rate, the sensor on the left
//! finger observes them, and each frame goes out on a pseudo-terminal exactly as the device
//! sends it (eFlesh: the AnySkin board's binary or text mode with the chips' rest field;
//! FlexiTac: the firmware's header and bytes), so tools written for the devices read
//! simulated data unchanged.

use anyhow::{Result, bail};
use hardware::driver::EFleshMode;
use hardware::eflesh;
use hardware::emulate;
use hardware::flexitac::{self, Layout};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sensor_models::{Observation, SensorKind};
use sim::{Simulator, splitmix64};

use crate::experiment::Experiment;
use crate::sensors::SensorSet;

/// Die temperature the emulated AnySkin chips report (degrees C).
pub const BOARD_TEMPERATURE_C: f32 = 30.0;

/// What the emulated device sends.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Wire {
    /// eFlesh through the AnySkin board.
    EFlesh(EFleshMode),
    /// FlexiTac on a pad of this layout.
    FlexiTac(Layout),
}

impl Wire {
    /// The sensor.
    pub fn kind(self) -> SensorKind {
        match self {
            Wire::EFlesh(_) => SensorKind::EFlesh,
            Wire::FlexiTac(_) => SensorKind::FlexiTac,
        }
    }
}

/// The observations of episode `episode` (of indentor `indentor`, the preset's protocol
/// and seed) by the sensor of `kind` on the left finger.
pub fn episode_observations(
    sim: &Simulator,
    sensors: &SensorSet,
    exp: &Experiment,
    kind: SensorKind,
    indentor: &str,
    episode: u64,
) -> Result<Vec<Observation>> {
    if kind == SensorKind::Daimon {
        bail!("Daimon has no serial wire format to emulate (its vendor software streams frames)");
    }
    let traj = sim.simulate(indentor, &exp.protocol, exp.seed, episode)?;
    let mut rng = ChaCha8Rng::seed_from_u64(splitmix64(sim::episode_seed(exp.seed, episode) ^ 1));
    let model = sensors.get(kind);
    Ok(traj
        .frames
        .iter()
        .map(|f| model.observe(&f.contacts[0], &mut rng))
        .collect())
}

/// One observation as the device's bytes.
pub fn wire_bytes(obs: &Observation, wire: Wire, sensors: &SensorSet) -> Result<Vec<u8>> {
    Ok(match (obs, wire) {
        (Observation::EFlesh(o), Wire::EFlesh(mode)) => {
            let f = emulate::eflesh_frame(o, &sensors.eflesh.rest_field_ut(), BOARD_TEMPERATURE_C);
            match mode {
                EFleshMode::Binary => eflesh::encode_binary(&f).to_vec(),
                EFleshMode::Text => eflesh::encode_text(&f).into_bytes(),
            }
        }
        (Observation::FlexiTac(o), Wire::FlexiTac(layout)) => {
            flexitac::encode(&emulate::flexitac_frame(o, layout))
        }
        (o, w) => bail!("a {} observation cannot go out as {w:?}", o.kind().name()),
    })
}
