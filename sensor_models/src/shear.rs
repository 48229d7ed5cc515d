//! Each pad skin's in-plane (tangential) stiffness: how far the skin's surface moves under a
//! tangential load, from the sensor's own elastic parameters. The grasp scene gives each pad
//! its sensor's value, so of two pads gripping one object the stiffer carries the larger
//! share of a tangential load (the two skins are springs in parallel).
//!
//! The stiffness depends on the contact's size; it is evaluated at one reference contact
//! radius, [`REFERENCE_CONTACT_RADIUS`], because the scene's skin is one spring per pad:
//! - a layer bonded to a rigid backing, thin against the contact (the Winkler beds of eFlesh
//!   and FlexiTac, and any layer in that limit), shears uniformly under the contact:
//!   `k = G pi a^2 / T`;
//! - a contact small against the layer loads it as a half-space: Mindlin's tangential
//!   stiffness of a circular contact, `k = 8 G a / (2 - nu)` (Johnson, *Contact Mechanics*,
//!   eq. 7.39 with the two bodies' compliances, one body rigid);
//! - the bonded Daimon gel (4 mm against contacts of a few mm) lies between the two limits;
//!   the larger of the two is used, a lower bound on the layer's stiffness that is exact in
//!   either limit (the rigid window only stiffens the layer).

use crate::daimon::DaimonParams;
use crate::eflesh::EFleshParams;
use crate::flexitac::FlexiTacParams;
use crate::observation::SensorKind;

/// The contact radius (m) at which the skins' tangential stiffness is evaluated: 3 mm, the
/// order of the grasp protocol's contacts at mid force (a 5 mm ball at 4 N on the Daimon
/// gel; the flat faces' contacts are wider, the edges' narrower).
pub const REFERENCE_CONTACT_RADIUS: f64 = 0.003;

/// Poisson's ratio assumed for FlexiTac's tape and laminate, whose Winkler bed gives only a
/// compressive modulus: 0.45, a rubbery anti-slip tape (assumption; no figure is published).
pub const FLEXITAC_POISSON_RATIO: f64 = 0.45;

/// Tangential stiffness (N/m) of a thin layer of shear modulus `g` (Pa) and thickness `t`
/// (m) bonded to a rigid backing, under a contact of radius `a` (m): `g pi a^2 / t`.
pub fn thin_layer(g: f64, t: f64, a: f64) -> f64 {
    g * std::f64::consts::PI * a * a / t
}

/// Mindlin's tangential stiffness (N/m) of a circular contact of radius `a` (m) on an
/// elastic half-space of shear modulus `g` (Pa) and Poisson's ratio `nu`: `8 g a / (2 - nu)`.
pub fn half_space(g: f64, nu: f64, a: f64) -> f64 {
    8.0 * g * a / (2.0 - nu)
}

/// The Daimon gel's tangential stiffness (N/m) at the reference contact: its bonded layer,
/// the larger of the half-space and thin-layer limits.
pub fn daimon(p: &DaimonParams) -> f64 {
    let g = shear_modulus(p.youngs_modulus, p.poisson_ratio);
    let a = REFERENCE_CONTACT_RADIUS;
    half_space(g, p.poisson_ratio, a).max(thin_layer(g, p.thickness, a))
}

/// The eFlesh lattice's tangential stiffness (N/m) at the reference contact: its Winkler
/// bed (8 mm, thin against the flesh's contacts) in shear, with the lattice's shear modulus
/// `flesh_modulus / 2 (1 + flesh_poisson)`.
pub fn eflesh(p: &EFleshParams) -> f64 {
    let g = shear_modulus(p.flesh_modulus, p.flesh_poisson);
    thin_layer(g, p.flesh_thickness, REFERENCE_CONTACT_RADIUS)
}

/// FlexiTac's tangential stiffness (N/m) at the reference contact, from the bed the contact
/// solve uses: a `foundation_modulus` `E / T` given directly becomes
/// `G / T = (E / T) / 2 (1 + nu)` with [`FLEXITAC_POISSON_RATIO`]; the laminate's layers
/// shear in series, `G / T = 1 / sum(T_i / G_i)` with `G_i = E_i / 2 (1 + nu_i)`.
pub fn flexitac(p: &FlexiTacParams) -> f64 {
    let g_over_t = match p.foundation_modulus {
        Some(k) => shear_modulus(k, FLEXITAC_POISSON_RATIO),
        None => {
            1.0 / p
                .layers
                .iter()
                .map(|l| l.thickness * 2.0 * (1.0 + l.poisson_ratio) / l.youngs_modulus)
                .sum::<f64>()
        }
    };
    let a = REFERENCE_CONTACT_RADIUS;
    g_over_t * std::f64::consts::PI * a * a
}

/// The shear modulus (Pa) of an isotropic solid of Young's modulus `e` (Pa) and Poisson's
/// ratio `nu`: `e / 2 (1 + nu)`.
fn shear_modulus(e: f64, nu: f64) -> f64 {
    e / (2.0 * (1.0 + nu))
}

/// Torsional stiffness (N m/rad) of a thin layer of shear modulus `g` (Pa) and thickness
/// `t` (m) bonded to a rigid backing, twisted under a contact of radius `a` (m): the layer
/// shears by `theta r / t` at radius `r`, so `M = g pi a^4 theta / (2 t)`.
pub fn thin_layer_torsion(g: f64, t: f64, a: f64) -> f64 {
    g * std::f64::consts::PI * a.powi(4) / (2.0 * t)
}

/// The torsional stiffness (N m/rad) of a circular contact of radius `a` (m) on an elastic
/// half-space of shear modulus `g` (Pa), without slip: `16 g a^3 / 3` (the twisted rigid
/// punch of Reissner and Sagoci, which Lubkin's no-slip Hertz contact shares; Johnson,
/// *Contact Mechanics*, 7.3). Poisson's ratio does not enter: torsion changes no volume.
pub fn half_space_torsion(g: f64, a: f64) -> f64 {
    16.0 * g * a.powi(3) / 3.0
}

/// One pad skin's stiffness against the grasp's loads at the reference contact: in-plane
/// shear (N/m) and twist about the pad normal (N m/rad).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Skin {
    /// Tangential stiffness (N/m).
    pub shear: f64,
    /// Torsional stiffness (N m/rad).
    pub torsion: f64,
}

impl Skin {
    /// A skin of `shear` (N/m) and `torsion` (N m/rad).
    pub fn new(shear: f64, torsion: f64) -> Self {
        Self { shear, torsion }
    }
}

/// The Daimon gel's torsional stiffness (N m/rad) at the reference contact: the larger of
/// the half-space and thin-layer limits, as for its shear.
pub fn daimon_torsion(p: &DaimonParams) -> f64 {
    let g = shear_modulus(p.youngs_modulus, p.poisson_ratio);
    let a = REFERENCE_CONTACT_RADIUS;
    half_space_torsion(g, a).max(thin_layer_torsion(g, p.thickness, a))
}

/// The eFlesh lattice's torsional stiffness (N m/rad) at the reference contact: its
/// Winkler bed twisted as a thin layer.
pub fn eflesh_torsion(p: &EFleshParams) -> f64 {
    let g = shear_modulus(p.flesh_modulus, p.flesh_poisson);
    thin_layer_torsion(g, p.flesh_thickness, REFERENCE_CONTACT_RADIUS)
}

/// FlexiTac's torsional stiffness (N m/rad) at the reference contact: its bed twisted as a
/// thin layer, `(G / T) pi a^4 / 2`, i.e. its shear stiffness [`flexitac`] (`(G / T) pi
/// a^2`) times `a^2 / 2`.
pub fn flexitac_torsion(p: &FlexiTacParams) -> f64 {
    let a = REFERENCE_CONTACT_RADIUS;
    flexitac(p) * a * a / 2.0
}

/// The skin of the sensor `kind` (shear and torsion), from the shipped parameters of the
/// three models as given.
pub fn skin(
    kind: SensorKind,
    daimon_p: &DaimonParams,
    eflesh_p: &EFleshParams,
    flexitac_p: &FlexiTacParams,
) -> Skin {
    let torsion = match kind {
        SensorKind::Daimon => daimon_torsion(daimon_p),
        SensorKind::EFlesh => eflesh_torsion(eflesh_p),
        SensorKind::FlexiTac => flexitac_torsion(flexitac_p),
    };
    Skin::new(
        skin_shear_stiffness(kind, daimon_p, eflesh_p, flexitac_p),
        torsion,
    )
}

/// The tangential stiffness (N/m) of the skin of the sensor `kind`, from the shipped
/// parameters of the three models as given.
pub fn skin_shear_stiffness(
    kind: SensorKind,
    daimon_p: &DaimonParams,
    eflesh_p: &EFleshParams,
    flexitac_p: &FlexiTacParams,
) -> f64 {
    match kind {
        SensorKind::Daimon => daimon(daimon_p),
        SensorKind::EFlesh => eflesh(eflesh_p),
        SensorKind::FlexiTac => flexitac(flexitac_p),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::SensorParams;

    #[test]
    fn the_limits_meet_where_the_layer_is_as_thick_as_the_contact_is_wide() {
        // The thin-layer value overtakes Mindlin's at a / t = 8 / (pi (2 - nu)).
        let (g, nu, t) = (4.0e5, 0.48, 0.004);
        let a = 8.0 / (std::f64::consts::PI * (2.0 - nu)) * t;
        assert!((thin_layer(g, t, a) / half_space(g, nu, a) - 1.0).abs() < 1e-12);
        // Thinner layers are stiffer than the half-space, thicker ones are not.
        assert!(thin_layer(g, 0.5 * t, a) > half_space(g, nu, a));
        assert!(thin_layer(g, 2.0 * t, a) < half_space(g, nu, a));
    }

    #[test]
    fn the_shipped_skins_differ_and_flexitac_s_thin_laminate_is_the_stiffest() {
        let d = daimon(&DaimonParams::builtin());
        let e = eflesh(&EFleshParams::builtin());
        let f = flexitac(&FlexiTacParams::builtin());
        // Daimon: G = 1.2 MPa / 2.96 = 0.405 MPa, Mindlin at 3 mm = 6.40 kN/m.
        assert!((d - 6397.0).abs() < 5.0, "daimon {d}");
        // eFlesh: G = 1.5 MPa / 2.6 = 0.577 MPa; x pi x 9 mm^2 / 8 mm = 2.04 kN/m.
        assert!((e - 2039.0).abs() < 1.0, "eflesh {e}");
        assert!(f > d && d > e, "flexitac {f}, daimon {d}, eflesh {e}");
    }

    #[test]
    fn torsion_has_the_limits_of_a_twisted_contact_and_each_skin_its_own() {
        // The thin layer overtakes the half-space at a / t = 32 / (3 pi).
        let (g, t) = (4.0e5, 0.004);
        let a = 32.0 / (3.0 * std::f64::consts::PI) * t;
        assert!((thin_layer_torsion(g, t, a) / half_space_torsion(g, a) - 1.0).abs() < 1e-12);
        // A thin layer's twist and shear stiffness differ by the polar radius of gyration
        // of the disc, a^2 / 2.
        let r = REFERENCE_CONTACT_RADIUS;
        assert!((thin_layer_torsion(g, t, r) / thin_layer(g, t, r) - r * r / 2.0).abs() < 1e-18);
        let d = daimon_torsion(&DaimonParams::builtin());
        let e = eflesh_torsion(&EFleshParams::builtin());
        let f = flexitac_torsion(&FlexiTacParams::builtin());
        // Daimon: 16 x 0.405 MPa x (3 mm)^3 / 3 = 0.0584 N m/rad (the half-space limit).
        assert!((d - 0.05838).abs() < 1e-4, "daimon {d}");
        // eFlesh: 2.04 kN/m x (3 mm)^2 / 2 = 9.18e-3 N m/rad.
        assert!((e - 9.176e-3).abs() < 1e-5, "eflesh {e}");
        assert!(f > e && d > e, "flexitac {f}, daimon {d}, eflesh {e}");
        let s = skin(
            SensorKind::EFlesh,
            &DaimonParams::builtin(),
            &EFleshParams::builtin(),
            &FlexiTacParams::builtin(),
        );
        assert_eq!(s, Skin::new(eflesh(&EFleshParams::builtin()), e));
    }
}
