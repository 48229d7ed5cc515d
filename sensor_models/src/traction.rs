//! Tangential traction over a contact: how the in-plane load of a [`Contact`] is spread over
//! the cells that carry its normal pressure, its torsion included.

use crate::contact::{Contact, Grid};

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

/// A contact's tangential traction over the pressure's cells.
#[derive(Debug, Clone, PartialEq)]
pub enum Traction {
    /// `q = c p` in every cell (no torsion): the factors of [`traction_per_pressure`], which
    /// lets a model transform the pressure alone.
    Proportional([f64; 2]),
    /// A field (Pa, along pad x and y), row-major like the pressure.
    Field {
        /// Along pad x.
        qx: Vec<f64>,
        /// Along pad y.
        qy: Vec<f64>,
    },
}

/// The tangential traction of `contact` over the cells of `grid` with pressure `p` (Pa),
/// its moment about the pad normal ([`Contact::torque`]) included.
///
/// Without torsion (or without touch, or while the contact slides as a whole) this is
/// [`traction_per_pressure`]'s proportional field. With a torque `T` the sticking traction
/// adds a rotation about the pressure centre `r0` in proportion to pressure and lever arm,
/// `q = (c + k z x (r - r0)) p` (the uniform-stick approximation of the translational load,
/// extended to the twist: each cell's share grows with its distance from the centre, as
/// in the elastic solution of a twisted contact, Johnson, *Contact Mechanics*, 7.3; the
/// translational part has no moment about the pressure centre). Each cell's traction is
/// capped at `friction p` along its own direction (the rim, where the lever is longest,
/// slips first: partial slip in torsion), and `k` is raised until the field's moment equals
/// `T`; a torque beyond what the whole contact can hold slips it in torsion, every cell at
/// `friction p` around the centre.
pub fn traction_of(contact: &Contact, grid: &Grid, p: &[f64]) -> Traction {
    let c = traction_per_pressure(contact);
    let torque = contact.torque;
    let total: f64 = p.iter().sum();
    if torque == 0.0 || contact.normal_force <= 0.0 || contact.sliding || total <= 0.0 {
        return Traction::Proportional(c);
    }
    debug_assert_eq!(p.len(), grid.len());
    // The pressure centre, and each loaded cell's lever arm from it.
    let (mut x0, mut y0) = (0.0, 0.0);
    for (k, &pk) in p.iter().enumerate() {
        if pk != 0.0 {
            x0 += pk * grid.x(k % grid.nx);
            y0 += pk * grid.y(k / grid.nx);
        }
    }
    let (x0, y0) = (x0 / total, y0 / total);
    // (cell, lever x, lever y, pressure) of every loaded cell.
    let cells: Vec<(usize, f64, f64, f64)> = p
        .iter()
        .enumerate()
        .filter(|(_, pk)| **pk > 0.0)
        .map(|(k, &pk)| (k, grid.x(k % grid.nx) - x0, grid.y(k / grid.nx) - y0, pk))
        .collect();
    let mu = contact.friction;
    // The uncapped traction per pressure of a cell with lever (dx, dy) at twist factor kt.
    let stick = |dx: f64, dy: f64, kt: f64| (c[0] - kt * dy, c[1] + kt * dx);
    // The same, capped at friction along its own direction.
    let per_pressure = |dx: f64, dy: f64, kt: f64| -> (f64, f64) {
        let (vx, vy) = stick(dx, dy, kt);
        let v2 = vx * vx + vy * vy;
        if v2 > mu * mu {
            let s = mu / v2.sqrt();
            (vx * s, vy * s)
        } else {
            (vx, vy)
        }
    };
    let target = torque / grid.cell_area();
    // Uncapped, the twist's moment is kt sum(p r^2) exactly (the translational part has none
    // about the pressure centre), and capping only lowers it.
    let polar: f64 = cells
        .iter()
        .map(|&(_, dx, dy, pk)| pk * (dx * dx + dy * dy))
        .sum();
    if polar <= 0.0 {
        // One loaded point has no lever: no moment can be carried.
        return Traction::Proportional(c);
    }
    let mut kt = target / polar;
    let fits = cells.iter().all(|&(_, dx, dy, _)| {
        let (vx, vy) = stick(dx, dy, kt);
        vx * vx + vy * vy <= mu * mu
    });
    if !fits {
        // Partial slip: the moment is a concave, increasing function of |kt| (each cell's
        // share grows linearly until it is capped, then stays), rising from below the torque
        // at the uncapped factor to the whole contact's torsional friction once every cell is
        // capped (at |kt| r_min >= mu + |c|). Newton's steps from the uncapped factor climb
        // to the torque from below; a step out of the bracket is bisected instead.
        let sign = target.signum();
        // (moment - torque, its derivative), signed so that both grow with |kt|.
        let f = |kt: f64| -> (f64, f64) {
            let (mut m, mut dm) = (0.0, 0.0);
            for &(_, dx, dy, pk) in &cells {
                let (vx, vy) = stick(dx, dy, kt);
                let v2 = vx * vx + vy * vy;
                let r2 = dx * dx + dy * dy;
                let cross = dx * vy - dy * vx;
                if v2 > mu * mu {
                    let v = v2.sqrt();
                    // d/dkt of mu (d x v) / |v|, with dv/dkt = z x d.
                    let along = -vx * dy + vy * dx;
                    m += pk * mu * cross / v;
                    dm += pk * mu * (r2 / v - cross * along / (v2 * v));
                } else {
                    m += pk * cross;
                    dm += pk * r2;
                }
            }
            ((m - target) * sign, dm)
        };
        let r_min = cells
            .iter()
            .map(|&(_, dx, dy, _)| dx.hypot(dy))
            .fold(f64::INFINITY, f64::min);
        let saturated = (mu + c[0].hypot(c[1])) / r_min.max(1e-12) * sign;
        if f(saturated).0 <= 0.0 {
            // Beyond what the contact holds: gross torsional slip, every cell at mu p around
            // the centre (the twist's direction dominating the translational one).
            kt = 1e3 * saturated;
        } else {
            let (mut lo, mut hi) = (kt, saturated);
            let tolerance = 1e-10 * target.abs();
            for _ in 0..100 {
                let (g, dg) = f(kt);
                if g.abs() <= tolerance {
                    break;
                }
                if g < 0.0 {
                    lo = kt;
                } else {
                    hi = kt;
                }
                let step = kt - g / (dg * sign);
                let inside = (step - lo) * (step - hi) < 0.0;
                kt = if inside && dg > 0.0 {
                    step
                } else {
                    0.5 * (lo + hi)
                };
            }
        }
    }
    let (mut qx, mut qy) = (vec![0.0; p.len()], vec![0.0; p.len()]);
    for &(k, dx, dy, pk) in &cells {
        let (ux, uy) = per_pressure(dx, dy, kt);
        qx[k] = ux * pk;
        qy[k] = uy * pk;
    }
    Traction::Field { qx, qy }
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

    /// A Hertzian pressure `p0 sqrt(1 - r^2 / a^2)` of total `force` on a 64 x 64 grid of
    /// 0.25 mm cells, centred at `at`; and a contact carrying `force` that matches it.
    fn hertz(force: f64, a: f64, at: [f64; 2]) -> (Grid, Vec<f64>, Contact) {
        let grid = Grid::covering(0.016, 0.016, 64, 64);
        let mut p: Vec<f64> = (0..grid.len())
            .map(|k| {
                let (x, y) = (grid.x(k % 64) - at[0], grid.y(k / 64) - at[1]);
                (1.0 - (x * x + y * y) / (a * a)).max(0.0).sqrt()
            })
            .collect();
        let sum: f64 = p.iter().sum::<f64>() * grid.cell_area();
        p.iter_mut().for_each(|v| *v *= force / sum);
        let c = Contact::pressed(
            Shape::Sphere { radius: 0.01 },
            UnitQuaternion::identity(),
            at,
            force,
        );
        (grid, p, c)
    }

    /// (force x, force y, moment about the pressure centre) of a field.
    fn resultants(grid: &Grid, p: &[f64], qx: &[f64], qy: &[f64]) -> (f64, f64, f64) {
        let total: f64 = p.iter().sum();
        let x0 = (0..p.len())
            .map(|k| p[k] * grid.x(k % grid.nx))
            .sum::<f64>()
            / total;
        let y0 = (0..p.len())
            .map(|k| p[k] * grid.y(k / grid.nx))
            .sum::<f64>()
            / total;
        let a = grid.cell_area();
        let (mut fx, mut fy, mut m) = (0.0, 0.0, 0.0);
        for k in 0..p.len() {
            let (dx, dy) = (grid.x(k % grid.nx) - x0, grid.y(k / grid.nx) - y0);
            fx += qx[k] * a;
            fy += qy[k] * a;
            m += (dx * qy[k] - dy * qx[k]) * a;
        }
        (fx, fy, m)
    }

    fn field(t: Traction) -> (Vec<f64>, Vec<f64>) {
        match t {
            Traction::Field { qx, qy } => (qx, qy),
            Traction::Proportional(c) => panic!("expected a field, got q = {c:?} p"),
        }
    }

    #[test]
    fn without_torsion_the_traction_stays_proportional_to_the_pressure() {
        let (grid, p, c) = hertz(3.0, 0.003, [0.001, -0.002]);
        let c = Contact {
            tangential_force: [0.4, -0.2],
            ..c
        };
        assert_eq!(
            traction_of(&c, &grid, &p),
            Traction::Proportional(traction_per_pressure(&c))
        );
    }

    #[test]
    fn a_held_twist_circulates_about_the_pressure_centre_with_the_torque_s_moment() {
        let (f, a, mu) = (3.0, 0.003, 0.8);
        let (grid, p, c) = hertz(f, a, [0.001, -0.002]);
        // A quarter of the contact's torsional friction (3 pi / 16) mu F a: no cell slips.
        let t = 0.25 * 3.0 * std::f64::consts::PI / 16.0 * mu * f * a;
        let c = Contact {
            tangential_force: [0.3, 0.0],
            ..c.with_torque(t)
        };
        let (qx, qy) = field(traction_of(&c, &grid, &p));
        let (fx, fy, m) = resultants(&grid, &p, &qx, &qy);
        assert!((m - t).abs() < 1e-9 * t, "moment {m} vs {t}");
        // The translational load is unchanged: the twist adds no net force.
        assert!((fx - 0.3).abs() < 1e-9 && fy.abs() < 1e-9, "{fx} {fy}");
        // Counter-clockwise seen from +z for a positive torque: +y traction on the +x side.
        let k = |x: f64, y: f64| {
            let i = ((x + 0.008) / grid.dx) as usize;
            let j = ((y + 0.008) / grid.dy) as usize;
            j * grid.nx + i
        };
        let (east, west) = (k(0.001 + 0.002, -0.002), k(0.001 - 0.002, -0.002));
        assert!(
            qy[east] > 0.0 && qy[west] < 0.0,
            "{} {}",
            qy[east],
            qy[west]
        );
        assert!(
            (0..p.len()).all(|k| qx[k].hypot(qy[k]) <= mu * p[k] * (1.0 + 1e-12)),
            "no cell beyond friction"
        );
    }

    #[test]
    fn a_twist_near_the_limit_slips_at_the_rim_first_and_beyond_it_slips_everywhere() {
        let (f, a, mu) = (3.0, 0.003, 0.8);
        let (grid, p, c) = hertz(f, a, [0.0, 0.0]);
        let full: f64 = {
            // Every cell at mu p around the centre: the grid's torsional friction.
            let area = grid.cell_area();
            (0..p.len())
                .map(|k| mu * p[k] * grid.x(k % 64).hypot(grid.y(k / 64)) * area)
                .sum()
        };
        let hertz_full = 3.0 * std::f64::consts::PI / 16.0 * mu * f * a;
        assert!(
            (full - hertz_full).abs() < 0.02 * hertz_full,
            "{full} vs {hertz_full}"
        );
        // 90 % of the limit: the moment is met; the outer cells slip, the inner ones stick.
        let c90 = c.clone().with_torque(0.9 * full);
        let (qx, qy) = field(traction_of(&c90, &grid, &p));
        let (_, _, m) = resultants(&grid, &p, &qx, &qy);
        assert!((m - 0.9 * full).abs() < 1e-6 * full, "{m}");
        let ratio = |k: usize| qx[k].hypot(qy[k]) / (mu * p[k]);
        let r = |k: usize| grid.x(k % 64).hypot(grid.y(k / 64));
        let loaded: Vec<usize> = (0..p.len()).filter(|&k| p[k] > 0.0).collect();
        let rim = loaded.iter().filter(|&&k| r(k) > 0.9 * a);
        assert!(rim.clone().count() > 0);
        assert!(
            rim.into_iter().all(|&k| ratio(k) > 1.0 - 1e-9),
            "the rim slips"
        );
        let centre = loaded.iter().filter(|&&k| r(k) < 0.2 * a);
        assert!(
            centre.into_iter().all(|&k| ratio(k) < 0.9),
            "the centre sticks"
        );
        // Twice the limit: gross torsional slip, every cell at mu p; the moment saturates.
        let c2 = c.with_torque(2.0 * full);
        let (qx, qy) = field(traction_of(&c2, &grid, &p));
        let (_, _, m) = resultants(&grid, &p, &qx, &qy);
        assert!((m - full).abs() < 1e-6 * full, "{m} vs {full}");
        let least = loaded
            .iter()
            .map(|&k| qx[k].hypot(qy[k]) / (mu * p[k]))
            .fold(f64::INFINITY, f64::min);
        assert!(least > 1.0 - 1e-9, "least {least}");
    }
}
