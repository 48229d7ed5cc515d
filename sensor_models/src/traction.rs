//! Tangential traction over a contact: how the in-plane load of a [`Contact`] is spread over
//! the cells that carry its normal pressure.

use crate::contact::Contact;

/// The tangential traction field (Pa, along pad x and y) over the cells with pressure `p`.
///
/// The friction coefficient is the contact's own (`Contact::friction`, the one the physics
/// scene decided sticking and sliding with), so the sensor models and the scene agree.
///
/// - Sticking: the tangential force, capped at the friction limit `friction * F_n`, is
///   carried in proportion to the pressure (each cell at the same fraction of its own
///   friction limit: the uniform-stick approximation).
/// - Sliding (gross slip): every cell carries its full kinetic friction `friction * p`,
///   along the slip (or, if no slip was recorded, along the tangential force).
pub fn traction(contact: &Contact, p: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let [cx, cy] = traction_per_pressure(contact);
    (
        p.iter().map(|v| v * cx).collect(),
        p.iter().map(|v| v * cy).collect(),
    )
}

/// The traction of [`traction`] per unit pressure, along pad x and y (dimensionless): both
/// regimes carry the tangential load in proportion to the pressure, `q = c p`, which lets a
/// model transform the pressure alone and scale its spectrum (see
/// [`crate::elastic::HalfSpace::displacement_of_pressure`]).
pub fn traction_per_pressure(contact: &Contact) -> [f64; 2] {
    let friction = contact.friction;
    let [fx, fy] = contact.tangential_force;
    let f_t = fx.hypot(fy);
    let limit = friction * contact.normal_force;
    let (sx, sy) = (contact.slip[0], contact.slip[1]);
    let s = sx.hypot(sy);
    if contact.normal_force <= 0.0 {
        [0.0, 0.0]
    } else if contact.sliding && (s > 0.0 || f_t > 0.0) {
        let (ux, uy) = if s > 0.0 {
            (sx / s, sy / s)
        } else {
            (fx / f_t, fy / f_t)
        };
        [friction * ux, friction * uy]
    } else if f_t > 0.0 {
        let scale = f_t.min(limit) / f_t / contact.normal_force;
        [fx * scale, fy * scale]
    } else {
        [0.0, 0.0]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::Shape;
    use nalgebra::UnitQuaternion;

    #[test]
    fn sliding_traction_is_the_contact_s_own_friction_times_the_pressure() {
        let p = vec![1000.0, 3000.0, 0.0, 2000.0];
        let base = Contact {
            tangential_force: [0.3, 0.4],
            slip: [0.0, -2e-4],
            sliding: true,
            ..Contact::pressed(
                Shape::Sphere { radius: 0.01 },
                UnitQuaternion::identity(),
                [0.0; 2],
                2.0,
            )
        };
        assert_eq!(base.friction, crate::DEFAULT_FRICTION);
        for mu in [0.3, 0.8, 1.2] {
            let (qx, qy) = traction(&base.clone().with_friction(mu), &p);
            for k in 0..p.len() {
                assert_eq!(qx[k], 0.0);
                // Along the slip (-y), at mu times the pressure.
                assert!((qy[k] + mu * p[k]).abs() < 1e-9, "{mu}: {}", qy[k]);
            }
        }
        // Sticking below the limit: the force itself, in proportion to the pressure.
        let stick = Contact {
            sliding: false,
            ..base.with_friction(0.3)
        };
        let (qx, _) = traction(&stick, &p);
        let per_pa = 0.3 / 2.0;
        assert!((qx[1] - per_pa * p[1]).abs() < 1e-9);
    }
}
