//! eFlesh (magnetic): magnets embedded in a 3D-printed cut-cell elastomer ("flesh") over a
//! board of five MLX90393 magnetometers (read out through the AnySkin board).
//!
//! Physics: the lattice's cells buckle and compress on their own, so the contact is solved on
//! a bed of springs (a Winkler layer of modulus `E / T`): the approach follows from the grasp
//! force exactly ([`WinklerLayer::solve`]), `F ~ d^2` for a ball and `F ~ d` for a flat face,
//! and the pressure and tangential traction of every cell follow ([`crate::traction`]). Below
//! the surface the flesh is an elastic layer of effective modulus `E` and Poisson ratio `nu`
//! bonded to the board: each magnet moves by the subsurface displacement field of those
//! tractions at its depth (the Boussinesq and Cerruti point solutions summed over the cells,
//! with Steinbrenner's rigid-base correction; [`subsurface`]) and its moment turns with the
//! small rotation `½ curl u` of the material around it. Each magnetometer reads the
//! superposed point-dipole fields of all magnets, `B = mu0 / (4 pi) (3 (m . r^) r^ - m) / r^3`,
//! plus the background field, with the MLX90393's noise, quantization and measurement range
//! (a reading beyond it clips, as the chip's output does); the host subtracts the rest
//! reading (zeroing).

use std::path::Path;

use nalgebra::Vector3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::SensorModel;
use crate::contact::{Contact, Grid};
use crate::elastic::{WinklerLayer, WinklerPad};
use crate::error::ParamError;
use crate::observation::{EFLESH_CHANNELS, EFleshObservation, Observation, SensorKind};
use crate::params::{Checker, SensorParams};
use crate::traction::traction_of;

pub mod subsurface;

use subsurface::{Influence, Layer, OUTPUTS};

/// Number of magnetometers (and magnets).
pub const MAGNETOMETERS: usize = 5;

/// mu0 / (4 pi) (T m / A).
const MU0_OVER_4PI: f64 = 1e-7;

/// Every eFlesh model parameter (`assets/sensors/eflesh.toml` documents each).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EFleshParams {
    /// Side of the square active area (m).
    pub width: f64,
    /// Flesh thickness from the board to the skin surface (m).
    pub flesh_thickness: f64,
    /// Effective Young's modulus of the cut-cell lattice (Pa): the Winkler bed's `E` and the
    /// elastic layer's.
    pub flesh_modulus: f64,
    /// Effective Poisson ratio of the lattice.
    pub flesh_poisson: f64,
    /// Cells per side of the contact grid.
    pub cells: usize,
    /// Height of the magnets' centres above the magnetometer plane (m).
    pub magnet_height: f64,
    /// Magnetic moment of each magnet (A m^2).
    pub magnet_moment: f64,
    /// Magnetometer positions in the pad plane (m), five of them.
    pub magnetometers: Vec<[f64; 2]>,
    /// Placement offset of each magnet from the chip below it (m), five of them.
    pub magnet_offsets: Vec<[f64; 2]>,
    /// Orientation of each magnet's moment along the pad normal: +1 or -1, five of them.
    pub magnet_polarity: Vec<f64>,
    /// Background (geomagnetic and environmental) field in the pad frame (uT).
    pub background_ut: [f64; 3],
    /// Quantization step of the x and y channels (uT).
    pub step_xy_ut: f64,
    /// Quantization step of the z channel (uT).
    pub step_z_ut: f64,
    /// Noise standard deviation on x, y, z (uT).
    pub noise_ut: [f64; 3],
    /// Measurement range of the x and y channels (uT): a reading clips at +-this.
    pub range_xy_ut: f64,
    /// Measurement range of the z channel (uT).
    pub range_z_ut: f64,
}

impl SensorParams for EFleshParams {
    const FILE: &'static str = "eflesh.toml";
    const SHIPPED: &'static str = include_str!("../../../assets/sensors/eflesh.toml");

    fn validate(&self, origin: &Path) -> Result<(), ParamError> {
        let mut c = Checker::new(origin);
        c.positive("width", self.width, 0.2, "m")
            .positive("flesh_thickness", self.flesh_thickness, 0.1, "m")
            .within("flesh_modulus", self.flesh_modulus, 1e2, 1e9, "Pa")
            .within("flesh_poisson", self.flesh_poisson, 0.0, 0.5, "")
            .count("cells", self.cells, 4, 1024)
            .require(
                "magnet_height",
                self.magnet_height > 0.0 && self.magnet_height < self.flesh_thickness,
                "a height in (0, flesh_thickness) m",
                self.magnet_height.to_string(),
            )
            .positive("magnet_moment", self.magnet_moment, 10.0, "A m^2")
            .within("step_xy_ut", self.step_xy_ut, 0.0, 1e3, "uT")
            .within("step_z_ut", self.step_z_ut, 0.0, 1e3, "uT")
            .positive("range_xy_ut", self.range_xy_ut, 1e6, "uT")
            .positive("range_z_ut", self.range_z_ut, 1e6, "uT");
        for (field, n) in [
            ("magnetometers", self.magnetometers.len()),
            ("magnet_offsets", self.magnet_offsets.len()),
            ("magnet_polarity", self.magnet_polarity.len()),
        ] {
            c.require(
                field,
                n == MAGNETOMETERS,
                "exactly 5 entries, one per magnetometer",
                format!("{n} entries"),
            );
        }
        for p in &self.magnet_polarity {
            c.require(
                "magnet_polarity",
                *p == 1.0 || *p == -1.0,
                "+1 or -1",
                p.to_string(),
            );
        }
        for (i, v) in self.noise_ut.iter().enumerate() {
            c.within(&format!("noise_ut[{i}]"), *v, 0.0, 1e3, "uT");
        }
        c.finish()
    }
}

/// The eFlesh model.
#[derive(Debug)]
pub struct EFlesh {
    params: EFleshParams,
    pad: WinklerPad,
    /// Response of each magnet to the traction on each contact cell.
    influence: Influence,
    /// Rest position of each magnet (pad frame, m).
    magnets: [Vector3<f64>; MAGNETOMETERS],
    /// Position of each chip (pad frame, m).
    chips: [Vector3<f64>; MAGNETOMETERS],
    /// Noise-free field at rest (T).
    rest: [f64; EFLESH_CHANNELS],
    /// The chips' noise-free rest reading (uT, clipped to the range): the host's zeroing
    /// baseline.
    baseline_ut: [f64; EFLESH_CHANNELS],
}

/// Where the magnets moved for one contact.
#[derive(Debug, Clone)]
pub struct EFleshState {
    /// Approach of the indentor into the flesh (m).
    pub approach: f64,
    /// Displacement of each magnet (pad frame, m).
    pub magnet_displacement: [Vector3<f64>; MAGNETOMETERS],
    /// Small rotation of each magnet (rotation vector in the pad frame, rad): its moment is
    /// the rest moment turned by it.
    pub magnet_rotation: [Vector3<f64>; MAGNETOMETERS],
    /// Noise-free field at each chip (T), x0, y0, z0, ... order.
    pub field: [f64; EFLESH_CHANNELS],
}

/// Field (T) at `at` of a point dipole of moment `m` (A m^2) at `from`.
pub fn dipole_field(m: &Vector3<f64>, from: &Vector3<f64>, at: &Vector3<f64>) -> Vector3<f64> {
    let r = at - from;
    let d = r.norm();
    let rh = r / d;
    (rh * (3.0 * m.dot(&rh)) - m) * (MU0_OVER_4PI / (d * d * d))
}

impl EFlesh {
    /// Builds the model.
    pub fn new(params: EFleshParams) -> Self {
        let t = params.flesh_thickness;
        let grid = Grid::covering(params.width, params.width, params.cells, params.cells);
        let pad = WinklerPad {
            grid,
            layer: WinklerLayer {
                modulus: params.flesh_modulus / params.flesh_thickness,
            },
        };
        let chips = std::array::from_fn(|i| {
            Vector3::new(params.magnetometers[i][0], params.magnetometers[i][1], -t)
        });
        let magnets: [Vector3<f64>; MAGNETOMETERS] = std::array::from_fn(|i| {
            let [cx, cy] = params.magnetometers[i];
            let [ox, oy] = params.magnet_offsets[i];
            Vector3::new(cx + ox, cy + oy, -t + params.magnet_height)
        });
        let layer = Layer {
            thickness: t,
            shear_modulus: params.flesh_modulus / (2.0 * (1.0 + params.flesh_poisson)),
            poisson: params.flesh_poisson,
        };
        let influence = Influence::new(&grid, &magnets, &layer);
        let mut model = Self {
            params,
            pad,
            influence,
            magnets,
            chips,
            rest: [0.0; EFLESH_CHANNELS],
            baseline_ut: [0.0; EFLESH_CHANNELS],
        };
        let zero = [Vector3::zeros(); MAGNETOMETERS];
        model.rest = model.field_with(&zero, &zero);
        model.baseline_ut = std::array::from_fn(|ch| model.clip(ch, model.rest[ch] * 1e6));
        model
    }

    /// The model's parameters.
    pub fn params(&self) -> &EFleshParams {
        &self.params
    }

    /// The rest reading of each channel (uT), background included: what the chips report
    /// before zeroing (noise-free, within the measurement range).
    pub fn rest_field_ut(&self) -> [f64; EFLESH_CHANNELS] {
        self.baseline_ut
    }

    /// The chip's output for a field of `ut` (uT) on channel `ch`: clipped to the measurement
    /// range of its axis.
    fn clip(&self, ch: usize, ut: f64) -> f64 {
        let range = if ch % 3 == 2 {
            self.params.range_z_ut
        } else {
            self.params.range_xy_ut
        };
        ut.clamp(-range, range)
    }

    /// Field (T) at the chips with the magnets displaced by `disp` and turned by `rot`
    /// (rotation vectors, rad).
    fn field_with(
        &self,
        disp: &[Vector3<f64>; MAGNETOMETERS],
        rot: &[Vector3<f64>; MAGNETOMETERS],
    ) -> [f64; EFLESH_CHANNELS] {
        let bg = Vector3::from(self.params.background_ut) * 1e-6;
        let moments: [Vector3<f64>; MAGNETOMETERS] = std::array::from_fn(|m| {
            let rest = Vector3::z() * (self.params.magnet_moment * self.params.magnet_polarity[m]);
            if rot[m] == Vector3::zeros() {
                rest
            } else {
                nalgebra::Rotation3::new(rot[m]) * rest
            }
        });
        let mut out = [0.0; EFLESH_CHANNELS];
        for (c, chip) in self.chips.iter().enumerate() {
            let mut b = bg;
            for (m, pos) in self.magnets.iter().enumerate() {
                b += dipole_field(&moments[m], &(pos + disp[m]), chip);
            }
            out[3 * c..3 * c + 3].copy_from_slice(b.as_slice());
        }
        out
    }

    /// The noise-free magnet displacements and field for `contact`.
    pub fn state(&self, contact: &Contact) -> EFleshState {
        let zero = [Vector3::zeros(); MAGNETOMETERS];
        if !contact.is_touching() {
            return EFleshState {
                approach: 0.0,
                magnet_displacement: zero,
                magnet_rotation: zero,
                field: self.rest,
            };
        }
        let sol = self.pad.solve(contact);
        let mut acc = [[0.0; OUTPUTS]; MAGNETOMETERS];
        self.influence.apply(
            &sol.pressure,
            &traction_of(contact, &self.pad.grid, &sol.pressure),
            &mut acc,
        );
        let h = self.params.magnet_height;
        let disp = acc.map(|a| {
            // The lattice cannot press a magnet into the board.
            Vector3::new(a[0], a[1], a[2].max(-0.9 * h))
        });
        let rot = acc.map(|a| Vector3::new(a[3], a[4], a[5]));
        EFleshState {
            approach: sol.approach,
            magnet_displacement: disp,
            magnet_rotation: rot,
            field: self.field_with(&disp, &rot),
        }
    }

    /// The reading for `state`: the chips' noisy, quantized output, clipped to the measurement
    /// range, minus the rest baseline (uT).
    pub fn reading(&self, state: &EFleshState, rng: &mut ChaCha8Rng) -> EFleshObservation {
        let p = &self.params;
        let mut field_ut = [0.0f32; EFLESH_CHANNELS];
        for (ch, out) in field_ut.iter_mut().enumerate() {
            let axis = ch % 3;
            let step = if axis == 2 { p.step_z_ut } else { p.step_xy_ut };
            let noisy =
                state.field[ch] * 1e6 + p.noise_ut[axis] * rng.sample::<f64, _>(StandardNormal);
            let code = if step > 0.0 {
                (noisy / step).round() * step
            } else {
                noisy
            };
            *out = (self.clip(ch, code) - self.baseline_ut[ch]) as f32;
        }
        EFleshObservation { field_ut }
    }
}

impl SensorModel for EFlesh {
    fn kind(&self) -> SensorKind {
        SensorKind::EFlesh
    }

    fn observe(&self, contact: &Contact, rng: &mut ChaCha8Rng) -> Observation {
        Observation::EFlesh(self.reading(&self.state(contact), rng))
    }

    fn indentation(&self, contact: &Contact) -> f64 {
        self.pad.indentation(contact)
    }

    fn force_at_indentation(&self, contact: &Contact, depth: f64) -> f64 {
        self.pad.force_at(contact, depth)
    }
}

#[cfg(test)]
mod tests;
