//! [`Observation`]: the native signal of one sensor for one frame, the boundary between
//! sensing and learning. Simulation and hardware both produce it; the dataset stores it; the
//! encoders consume it. Units are the ones the paper's preprocessing works in, named on each
//! field (not SI: the paper's contact-gating thresholds are stated in these units).

use serde::{Deserialize, Serialize};

/// The three sensors of the paper, by their one-letter ids.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SensorKind {
    /// D: vision-based (camera under a gel).
    Daimon,
    /// E: magnetic (magnets in an elastomer over magnetometers).
    EFlesh,
    /// F: resistive (piezoresistive taxel matrix).
    FlexiTac,
}

impl SensorKind {
    /// All three, in the paper's order D, E, F.
    pub const ALL: [SensorKind; 3] = [SensorKind::Daimon, SensorKind::EFlesh, SensorKind::FlexiTac];

    /// The paper's one-letter id.
    pub fn letter(self) -> char {
        match self {
            SensorKind::Daimon => 'D',
            SensorKind::EFlesh => 'E',
            SensorKind::FlexiTac => 'F',
        }
    }

    /// The lowercase name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            SensorKind::Daimon => "daimon",
            SensorKind::EFlesh => "eflesh",
            SensorKind::FlexiTac => "flexitac",
        }
    }

    /// Parses a name (`daimon`, `eflesh`, `flexitac`) or letter (`D`, `E`, `F`).
    pub fn parse(s: &str) -> Option<Self> {
        match s.to_ascii_lowercase().as_str() {
            "daimon" | "d" => Some(SensorKind::Daimon),
            "eflesh" | "e" => Some(SensorKind::EFlesh),
            "flexitac" | "f" => Some(SensorKind::FlexiTac),
            _ => None,
        }
    }
}

impl std::str::FromStr for SensorKind {
    type Err = String;
    /// As [`SensorKind::parse`], with an error naming the accepted spellings.
    fn from_str(s: &str) -> Result<Self, String> {
        Self::parse(s.trim()).ok_or_else(|| {
            format!("unknown sensor `{s}`: expected daimon, eflesh or flexitac (or D, E, F)")
        })
    }
}

impl std::fmt::Display for SensorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Side of the Daimon image fed to the encoder (pixels).
pub const DAIMON_SIZE: usize = 224;
/// Number of eFlesh channels: 5 magnetometers x (Bx, By, Bz).
pub const EFLESH_CHANNELS: usize = 15;
/// FlexiTac rows and columns.
pub const FLEXITAC_ROWS: usize = 12;
/// FlexiTac columns.
pub const FLEXITAC_COLS: usize = 16;

/// A Daimon frame: the gel's deformation as the vendor software reports it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DaimonObservation {
    /// 224 x 224 x 3, row-major, channels last: (depth, shear x, shear y), all in
    /// millimetres. Depth is the gel surface's depression (positive into the gel); shear is
    /// the surface's in-plane displacement along pad x and y. Row 0 is pad y = -height/2.
    pub image: Vec<f32>,
}

/// An eFlesh frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EFleshObservation {
    /// Baseline-subtracted magnetic flux density (microtesla), ordered
    /// x0, y0, z0, ..., x4, y4, z4 as the public host software orders it.
    pub field_ut: [f32; EFLESH_CHANNELS],
}

/// A FlexiTac frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FlexiTacObservation {
    /// 12 x 16 bytes as the firmware sends them (10-bit ADC >> 2), row-major.
    pub raw: Vec<u8>,
    /// 12 x 16 processed pressure in [0, 1]: the public host processing
    /// clip(raw - baseline - 25, 0, 100) / 100, row-major.
    pub pressure: Vec<f32>,
}

/// One sensor's native signal for one frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "sensor", rename_all = "lowercase")]
pub enum Observation {
    /// Vision-based.
    Daimon(DaimonObservation),
    /// Magnetic.
    EFlesh(EFleshObservation),
    /// Resistive.
    FlexiTac(FlexiTacObservation),
}

impl Observation {
    /// Which sensor produced it.
    pub fn kind(&self) -> SensorKind {
        match self {
            Observation::Daimon(_) => SensorKind::Daimon,
            Observation::EFlesh(_) => SensorKind::EFlesh,
            Observation::FlexiTac(_) => SensorKind::FlexiTac,
        }
    }
}

impl DaimonObservation {
    /// One channel (0 depth, 1 shear x, 2 shear y) as a 224 x 224 row-major plane (mm).
    pub fn channel(&self, c: usize) -> Vec<f32> {
        self.image.iter().skip(c).step_by(3).copied().collect()
    }
}
