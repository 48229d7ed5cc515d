//! Tangential traction over a contact: how the in-plane load of a [`Contact`] is spread over
//! the cells that carry its normal pressure.

use crate::contact::Contact;

/// The tangential traction field (Pa, along pad x and y) over the cells with pressure `p`.
///
/// - Sticking: the tangential force, capped at the friction limit `friction * F_n`, is
///   carried in proportion to the pressure (each cell at the same fraction of its own
///   friction limit: the uniform-stick approximation).
/// - Sliding (gross slip): every cell carries its full kinetic friction `friction * p`,
///   along the slip (or, if no slip was recorded, along the tangential force).
pub fn traction(contact: &Contact, p: &[f64], friction: f64) -> (Vec<f64>, Vec<f64>) {
    let [fx, fy] = contact.tangential_force;
    let f_t = fx.hypot(fy);
    let limit = friction * contact.normal_force;
    let (sx, sy) = (contact.slip[0], contact.slip[1]);
    let s = sx.hypot(sy);
    // Traction per unit pressure along x and y.
    let (cx, cy) = if contact.normal_force <= 0.0 {
        (0.0, 0.0)
    } else if contact.sliding && (s > 0.0 || f_t > 0.0) {
        let (ux, uy) = if s > 0.0 {
            (sx / s, sy / s)
        } else {
            (fx / f_t, fy / f_t)
        };
        (friction * ux, friction * uy)
    } else if f_t > 0.0 {
        let scale = f_t.min(limit) / f_t / contact.normal_force;
        (fx * scale, fy * scale)
    } else {
        (0.0, 0.0)
    };
    (
        p.iter().map(|v| v * cx).collect(),
        p.iter().map(|v| v * cy).collect(),
    )
}
