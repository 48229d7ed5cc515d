//! FlexiTac (resistive): a laminate of flexible circuit, piezoresistive film (Velostat) and
//! flexible circuit, covered with anti-slip tape; a 12 x 16 taxel matrix scanned row by
//! column and read by one ADC.
//!
//! Physics, stage by stage:
//! - Contact: the tape and laminate are a thin layer on the rigid finger, a bed of springs
//!   ([`WinklerLayer`]) whose modulus is the public simulation's 5000 N/m per 2 mm taxel.
//!   The pressure is solved on a grid finer than the taxels and integrated over each taxel.
//! - Transduction: the film's conductance rises monotonically and sub-linearly with
//!   pressure, `G = G_rest + G_ref_p (P / P_ref)^n` (n < 1), with a fixed taxel-to-taxel gain
//!   spread of the unit (manufacturing).
//! - Readout: the public firmware drives one column through a shift register, selects one
//!   row through a multiplexer into a reference resistor, and reads it with a 10-bit ADC.
//!   The passive matrix is solved exactly as a resistor network for every (row, column)
//!   selection: every taxel a conductance between its row and column, the driver and
//!   multiplexer with their own resistance, unselected rows floating, unselected columns
//!   floating or held low (`idle_column_resistance`). Floating lines give the sneak paths
//!   of a passive matrix (three pressed corners of a rectangle light the fourth); lines
//!   held low make pressed taxels shunt their row's sense current instead. Either way this
//!   is the matrix's row/column crosstalk, not an added fudge term.
//! - Wire and host: the 10-bit code, with ADC noise, is sent shifted right by 2 (one byte);
//!   the host subtracts the rest baseline (the median of its first 30 frames, the noise-free
//!   rest reading here) and keeps clip(raw - baseline - 25, 0, 100) / 100.

use std::path::Path;

use nalgebra::{DMatrix, DVector};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::SensorModel;
use crate::contact::{Contact, Grid};
use crate::elastic::{WinklerLayer, WinklerPad};
use crate::error::ParamError;
use crate::observation::{
    FLEXITAC_COLS, FLEXITAC_ROWS, FlexiTacObservation, Observation, SensorKind,
};
use crate::params::{Checker, SensorParams};

/// Every FlexiTac model parameter (`assets/sensors/flexitac.toml` documents each).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlexiTacParams {
    /// Taxel rows (along pad y); the paper's grid has 12.
    pub rows: usize,
    /// Taxel columns (along pad x); the paper's grid has 16.
    pub cols: usize,
    /// Taxel pitch (m).
    pub pitch: f64,
    /// Contact-grid subcells per taxel side.
    pub subcells: usize,
    /// Foundation modulus of tape and laminate (N/m^3).
    pub foundation_modulus: f64,
    /// Film conductance of an unloaded taxel (S).
    pub rest_conductance: f64,
    /// Pressure-dependent conductance at the reference pressure (S).
    pub conductance_at_reference: f64,
    /// Reference pressure (Pa).
    pub reference_pressure: f64,
    /// Exponent of the conductance-pressure law (sub-linear: below 1).
    pub exponent: f64,
    /// Standard deviation of the log taxel gain across the unit (manufacturing spread).
    pub gain_spread: f64,
    /// Seed of this unit's fixed gain pattern.
    pub unit_seed: u64,
    /// Reference (sense) resistor from the selected row to ground (ohm).
    pub reference_resistance: f64,
    /// Output resistance of the column driver (ohm).
    pub driver_resistance: f64,
    /// Resistance from an unselected column to ground (ohm): the driver resistance for
    /// push-pull outputs held low, very large for high-impedance (floating) outputs.
    pub idle_column_resistance: f64,
    /// On-resistance of the row multiplexer (ohm).
    pub mux_resistance: f64,
    /// ADC resolution (bits).
    pub adc_bits: u32,
    /// Bits dropped before sending (the firmware sends code >> 2).
    pub wire_shift: u32,
    /// ADC noise, standard deviation in ADC counts.
    pub adc_noise_counts: f64,
    /// Host processing dead band above the baseline (wire counts).
    pub deadband: f64,
    /// Host processing span (wire counts) mapped to 1.
    pub span: f64,
}

impl SensorParams for FlexiTacParams {
    const FILE: &'static str = "flexitac.toml";
    const SHIPPED: &'static str = include_str!("../../assets/sensors/flexitac.toml");

    fn validate(&self, origin: &Path) -> Result<(), ParamError> {
        Checker::new(origin)
            .require(
                "rows",
                self.rows == FLEXITAC_ROWS,
                "12 (the paper's 12 x 16 grid)",
                self.rows.to_string(),
            )
            .require(
                "cols",
                self.cols == FLEXITAC_COLS,
                "16 (the paper's 12 x 16 grid)",
                self.cols.to_string(),
            )
            .positive("pitch", self.pitch, 0.02, "m")
            .count("subcells", self.subcells, 1, 16)
            .within(
                "foundation_modulus",
                self.foundation_modulus,
                1e5,
                1e13,
                "N/m^3",
            )
            .within("rest_conductance", self.rest_conductance, 0.0, 1.0, "S")
            .positive(
                "conductance_at_reference",
                self.conductance_at_reference,
                1.0,
                "S",
            )
            .positive("reference_pressure", self.reference_pressure, 1e8, "Pa")
            .within("exponent", self.exponent, 0.05, 1.0, "(sub-linear)")
            .within("gain_spread", self.gain_spread, 0.0, 1.0, "")
            .positive(
                "reference_resistance",
                self.reference_resistance,
                1e9,
                "ohm",
            )
            .within("driver_resistance", self.driver_resistance, 0.0, 1e6, "ohm")
            .within(
                "idle_column_resistance",
                self.idle_column_resistance,
                0.0,
                1e15,
                "ohm",
            )
            .within("mux_resistance", self.mux_resistance, 0.0, 1e6, "ohm")
            .require(
                "adc_bits",
                (8..=16).contains(&self.adc_bits),
                "8 to 16 bits",
                self.adc_bits.to_string(),
            )
            .require(
                "wire_shift",
                self.wire_shift < self.adc_bits && self.adc_bits - self.wire_shift <= 8,
                "a shift leaving at most 8 bits (one byte on the wire)",
                self.wire_shift.to_string(),
            )
            .within(
                "adc_noise_counts",
                self.adc_noise_counts,
                0.0,
                100.0,
                "counts",
            )
            .within("deadband", self.deadband, 0.0, 255.0, "wire counts")
            .positive("span", self.span, 255.0, "wire counts")
            .finish()
    }
}

/// The FlexiTac model.
#[derive(Debug)]
pub struct FlexiTac {
    params: FlexiTacParams,
    pad: WinklerPad,
    /// Fixed gain of each taxel (unit's manufacturing spread), row-major.
    gain: Vec<f64>,
    /// Noise-free rest code of each taxel (ADC counts): the host's baseline before the shift.
    rest_code: Vec<f64>,
}

/// What one contact does to the pad, before the ADC.
#[derive(Debug, Clone)]
pub struct FlexiTacState {
    /// Approach of the indentor into the tape and laminate (m).
    pub approach: f64,
    /// Force carried by each taxel (N), row-major.
    pub taxel_force: Vec<f64>,
    /// Noise-free ADC code of each taxel (counts), row-major.
    pub code: Vec<f64>,
}

impl FlexiTac {
    /// Builds the model.
    pub fn new(params: FlexiTacParams) -> Self {
        let (r, c, s) = (params.rows, params.cols, params.subcells);
        let pad = WinklerPad {
            grid: Grid::covering(
                c as f64 * params.pitch,
                r as f64 * params.pitch,
                c * s,
                r * s,
            ),
            layer: WinklerLayer {
                modulus: params.foundation_modulus,
            },
        };
        let mut unit = ChaCha8Rng::seed_from_u64(params.unit_seed);
        let gain = (0..r * c)
            .map(|_| (params.gain_spread * unit.sample::<f64, _>(StandardNormal)).exp())
            .collect();
        let mut model = Self {
            params,
            pad,
            gain,
            rest_code: Vec::new(),
        };
        model.rest_code = model.codes(&vec![0.0; r * c]);
        model
    }

    /// The model's parameters.
    pub fn params(&self) -> &FlexiTacParams {
        &self.params
    }

    fn max_code(&self) -> f64 {
        ((1u32 << self.params.adc_bits) - 1) as f64
    }

    /// Film conductance of each taxel under its force (S).
    fn conductances(&self, taxel_force: &[f64]) -> Vec<f64> {
        let p = &self.params;
        let area = p.pitch * p.pitch;
        taxel_force
            .iter()
            .zip(&self.gain)
            .map(|(f, g)| {
                p.rest_conductance
                    + g * p.conductance_at_reference
                        * (f / area / p.reference_pressure).max(0.0).powf(p.exponent)
            })
            .collect()
    }

    /// Noise-free ADC codes of the scanned matrix under `taxel_force` (N): one nodal
    /// analysis of the resistor network per (row, column) selection.
    fn codes(&self, taxel_force: &[f64]) -> Vec<f64> {
        let p = &self.params;
        let (nr, nc) = (p.rows, p.cols);
        let g = self.conductances(taxel_force);
        let g_sense = 1.0 / (p.reference_resistance + p.mux_resistance);
        // A driver of zero resistance is an ideal source; keep the network well-posed.
        let g_drv = 1.0 / p.driver_resistance.max(1e-3);
        let g_idle = 1.0 / p.idle_column_resistance.max(1e-3);
        let n = nr + nc;
        // Conductance matrix without the row selection: rows 0..nr, columns nr..nr+nc.
        let mut base = DMatrix::<f64>::zeros(n, n);
        for r in 0..nr {
            for c in 0..nc {
                let gv = g[r * nc + c];
                let (i, j) = (r, nr + c);
                base[(i, i)] += gv;
                base[(j, j)] += gv;
                base[(i, j)] -= gv;
                base[(j, i)] -= gv;
            }
        }
        for c in 0..nc {
            base[(nr + c, nr + c)] += g_idle;
        }
        let mut code = vec![0.0; nr * nc];
        for r in 0..nr {
            let mut m = base.clone();
            m[(r, r)] += g_sense;
            for c in 0..nc {
                // Column c driven to Vcc = 1 through its driver; the others idle.
                let mut mc = m.clone();
                mc[(nr + c, nr + c)] += g_drv - g_idle;
                let mut rhs = DVector::<f64>::zeros(n);
                rhs[nr + c] = g_drv;
                let v = mc
                    .lu()
                    .solve(&rhs)
                    .expect("the scanned network is non-singular");
                // The ADC reads the sense resistor's voltage.
                let v_adc =
                    v[r] * p.reference_resistance / (p.reference_resistance + p.mux_resistance);
                code[r * nc + c] = v_adc * self.max_code();
            }
        }
        code
    }

    /// The noise-free state for `contact`.
    pub fn state(&self, contact: &Contact) -> FlexiTacState {
        let p = &self.params;
        let (nr, nc, s) = (p.rows, p.cols, p.subcells);
        let mut taxel_force = vec![0.0; nr * nc];
        let mut approach = 0.0;
        if contact.is_touching() {
            let sol = self.pad.solve(contact);
            approach = sol.approach;
            for (k, pr) in sol.pressure.iter().enumerate() {
                let (j, i) = (k / self.pad.grid.nx, k % self.pad.grid.nx);
                taxel_force[(j / s) * nc + i / s] += pr * self.pad.grid.cell_area();
            }
        }
        let code = if contact.is_touching() {
            self.codes(&taxel_force)
        } else {
            self.rest_code.clone()
        };
        FlexiTacState {
            approach,
            taxel_force,
            code,
        }
    }

    /// The frame the firmware sends and the host processes for `state`.
    pub fn reading(&self, state: &FlexiTacState, rng: &mut ChaCha8Rng) -> FlexiTacObservation {
        let p = &self.params;
        let max = self.max_code();
        let mut raw = Vec::with_capacity(state.code.len());
        let mut pressure = Vec::with_capacity(state.code.len());
        for (code, rest) in state.code.iter().zip(&self.rest_code) {
            let noisy = (code + p.adc_noise_counts * rng.sample::<f64, _>(StandardNormal))
                .round()
                .clamp(0.0, max);
            let byte = (noisy as u32 >> p.wire_shift) as u8;
            let baseline = (rest.round() as u32 >> p.wire_shift) as f64;
            let value = (byte as f64 - baseline - p.deadband).clamp(0.0, p.span) / p.span;
            raw.push(byte);
            pressure.push(value as f32);
        }
        FlexiTacObservation { raw, pressure }
    }
}

impl SensorModel for FlexiTac {
    fn kind(&self) -> SensorKind {
        SensorKind::FlexiTac
    }

    fn observe(&self, contact: &Contact, rng: &mut ChaCha8Rng) -> Observation {
        Observation::FlexiTac(self.reading(&self.state(contact), rng))
    }

    fn indentation(&self, contact: &Contact) -> f64 {
        self.pad.indentation(contact)
    }

    fn force_at_indentation(&self, contact: &Contact, depth: f64) -> f64 {
        self.pad.force_at(contact, depth)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;
    use nalgebra::UnitQuaternion;

    fn press(shape: Shape, center: [f64; 2], force: f64) -> Contact {
        Contact::pressed(shape, UnitQuaternion::identity(), center, force)
    }

    #[test]
    fn taxel_forces_integrate_to_the_normal_force_and_the_signal_tracks_it() {
        let m = FlexiTac::new(FlexiTacParams::builtin());
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut last = -1.0;
        // The 10 x 10 mm punch covers about 30 taxels; none saturates below about 8 N.
        for f in [0.5, 1.0, 2.0, 4.0, 8.0] {
            let c = press(
                Shape::Cuboid {
                    half_extents: [0.005, 0.005, 0.01],
                },
                [0.001, -0.002],
                f,
            );
            let s = m.state(&c);
            let total: f64 = s.taxel_force.iter().sum();
            assert!((total / f - 1.0).abs() < 1e-9, "{total} N carried of {f} N");
            let o = m.reading(&s, &mut rng);
            let sum: f32 = o.pressure.iter().sum();
            assert!(sum as f64 > last, "{f} N: grid sum {sum} not above {last}");
            last = sum as f64;
        }
    }

    #[test]
    fn rest_reads_baseline_plus_noise_and_processes_to_zero() {
        let m = FlexiTac::new(FlexiTacParams::builtin());
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let c = press(Shape::Sphere { radius: 0.004 }, [0.0, 0.0], 0.0);
        for _ in 0..50 {
            let Observation::FlexiTac(o) = m.observe(&c, &mut rng) else {
                unreachable!()
            };
            assert!(o.pressure.iter().all(|&v| v == 0.0));
            for (b, rest) in o.raw.iter().zip(&m.rest_code) {
                let base = rest / 4.0;
                assert!((*b as f64 - base).abs() <= 2.0, "raw {b} vs rest {base}");
            }
        }
    }

    #[test]
    fn floating_lines_light_the_fourth_corner_of_a_pressed_rectangle() {
        // Sneak path of a passive matrix with floating lines: reading (9, 12) while (5, 3),
        // (5, 12) and (9, 3) are pressed sends current col 12 -> row 5 -> col 3 -> row 9.
        let m = FlexiTac::new(FlexiTacParams::builtin());
        let nc = m.params.cols;
        let mut three = vec![0.0; 12 * 16];
        for (r, c) in [(5, 3), (5, 12), (9, 3)] {
            three[r * nc + c] = 1.0;
        }
        let ghost = m.codes(&three)[9 * nc + 12];
        let rest = m.rest_code[9 * nc + 12];
        let pressed = m.codes(&three)[5 * nc + 3];
        assert!(
            ghost > rest + 0.2 * (pressed - rest),
            "ghost {ghost} vs rest {rest}, pressed {pressed}"
        );
        // A taxel sharing neither row nor column with two pressed ones is barely lifted.
        let mut two = vec![0.0; 12 * 16];
        two[5 * nc + 3] = 1.0;
        two[5 * nc + 12] = 1.0;
        let lone = m.codes(&two)[9 * nc + 7];
        assert!(
            lone < m.rest_code[9 * nc + 7] + 0.05 * (pressed - rest),
            "lone taxel {lone}"
        );
    }

    #[test]
    fn grounded_lines_let_a_pressed_taxel_shunt_its_row() {
        // With idle columns held low, the same force on (5, 3) reads lower when another
        // taxel of row 5 is pressed too: it shunts the row's sense current to ground.
        let mut params = FlexiTacParams::builtin();
        params.idle_column_resistance = params.driver_resistance;
        let m = FlexiTac::new(params);
        let nc = m.params.cols;
        let k = 5 * nc + 3;
        let mut alone = vec![0.0; 12 * 16];
        alone[k] = 0.5;
        let mut shared = alone.clone();
        shared[5 * nc + 12] = 2.0;
        let (a, b) = (m.codes(&alone)[k], m.codes(&shared)[k]);
        assert!(
            b < 0.9 * a,
            "code {b} with a neighbour pressed vs {a} alone"
        );
    }

    #[test]
    fn winkler_flat_punch_force_is_linear_in_indentation() {
        let m = FlexiTac::new(FlexiTacParams::builtin());
        let c = press(
            Shape::Cuboid {
                half_extents: [0.004, 0.004, 0.01],
            },
            [0.0, 0.0],
            1.0,
        );
        let f1 = m.force_at_indentation(&c, 0.1e-3);
        let f2 = m.force_at_indentation(&c, 0.2e-3);
        assert!((f2 / f1 - 2.0).abs() < 1e-9);
        // k A d: 1.25e9 N/m^3 x 64 mm^2 x 0.1 mm.
        assert!(
            (f1 / (1.25e9 * 64e-6 * 0.1e-3) - 1.0).abs() < 1e-6,
            "{f1} N"
        );
    }
}
