//! The three sensor models, built once from their parameter files.

use std::path::Path;

use anyhow::Result;
use sensor_models::{
    Daimon, DaimonParams, EFlesh, EFleshParams, FlexiTac, FlexiTacParams, SensorKind, SensorModel,
    SensorParams,
};

/// One model per sensor, ready to observe contacts.
#[derive(Debug)]
pub struct SensorSet {
    /// Vision-based.
    pub daimon: Daimon,
    /// Magnetic.
    pub eflesh: EFlesh,
    /// Resistive.
    pub flexitac: FlexiTac,
}

impl SensorSet {
    /// Loads `daimon.toml`, `eflesh.toml` and `flexitac.toml` from `dir`.
    pub fn load(dir: &Path) -> Result<Self> {
        Ok(Self {
            daimon: Daimon::new(DaimonParams::load(&dir.join("daimon.toml"))?),
            eflesh: EFlesh::new(EFleshParams::load(&dir.join("eflesh.toml"))?),
            flexitac: FlexiTac::new(FlexiTacParams::load(&dir.join("flexitac.toml"))?),
        })
    }

    /// The model of `kind`.
    pub fn get(&self, kind: SensorKind) -> &dyn SensorModel {
        match kind {
            SensorKind::Daimon => &self.daimon,
            SensorKind::EFlesh => &self.eflesh,
            SensorKind::FlexiTac => &self.flexitac,
        }
    }

    /// The skin (shear and torsional stiffness, `sensor_models::shear::skin`) of the sensor
    /// `kind`: what the grasp scene gives the pad that sensor is on.
    pub fn skin(&self, kind: SensorKind) -> sensor_models::shear::Skin {
        sensor_models::shear::skin(
            kind,
            self.daimon.params(),
            self.eflesh.params(),
            self.flexitac.params(),
        )
    }

    /// The two pads' skins with `left` and `right` mounted.
    pub fn skins(&self, left: SensorKind, right: SensorKind) -> [sensor_models::shear::Skin; 2] {
        [self.skin(left), self.skin(right)]
    }
}

/// Loads only the model of `kind` from its parameter file in `dir` (the probe needs one).
pub fn load_one(dir: &Path, kind: SensorKind) -> Result<Box<dyn SensorModel>> {
    let path = dir.join(format!("{}.toml", kind.name()));
    Ok(match kind {
        SensorKind::Daimon => Box::new(Daimon::new(DaimonParams::load(&path)?)),
        SensorKind::EFlesh => Box::new(EFlesh::new(EFleshParams::load(&path)?)),
        SensorKind::FlexiTac => Box::new(FlexiTac::new(FlexiTacParams::load(&path)?)),
    })
}
