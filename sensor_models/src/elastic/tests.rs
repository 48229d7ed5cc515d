use super::layer::gauss_legendre;
use super::*;

#[test]
fn cell_integral_of_inv_r_matches_a_point_load_far_away() {
    let (a, b) = (0.5e-3, 0.5e-3);
    let (x, y) = (8e-3, 3e-3);
    let exact = cell_integral(prim::inv_r, x, y, a, b);
    let point = 4.0 * a * b / (x * x + y * y).sqrt();
    assert!((exact / point - 1.0).abs() < 1e-3, "{exact} vs {point}");
    // The self cell: 4 a ln(1 + sqrt 2) * 2 for a square (Love 1929).
    let own = cell_integral(prim::inv_r, 0.0, 0.0, a, a);
    let love = 8.0 * a * (1.0 + 2f64.sqrt()).ln();
    assert!((own / love - 1.0).abs() < 1e-12, "{own} vs {love}");
}

#[test]
fn other_primitives_differentiate_to_their_kernels() {
    // Mixed finite difference of each primitive against its kernel at a generic point.
    let (u, v, e) = (1.3e-3, -0.7e-3, 1e-7);
    let mixed = |p: fn(f64, f64) -> f64| {
        (p(u + e, v + e) - p(u - e, v + e) - p(u + e, v - e) + p(u - e, v - e)) / (4.0 * e * e)
    };
    let r = u.hypot(v);
    assert!((mixed(prim::inv_r) * r - 1.0).abs() < 1e-4);
    assert!((mixed(prim::u2_r3) / (u * u / r.powi(3)) - 1.0).abs() < 1e-4);
    assert!((mixed(prim::uv_r3) / (u * v / r.powi(3)) - 1.0).abs() < 1e-4);
    assert!((mixed(prim::u_r2) / (u / (r * r)) - 1.0).abs() < 1e-4);
}

/// The transfer matrix of the layer's plane-strain equations, integrated from the free
/// surface to the clamped base by RK4: the surface response to a unit load, independent of
/// the closed forms. `normal` selects the load: a pressure (returns the normal and the
/// coupling compliance) or a tangential traction along `k` (returns the tangential one),
/// each times `G k`.
fn layer_by_transfer_matrix(t: f64, nu: f64, normal: bool) -> (f64, f64) {
    // Units G = k = 1, h = t. Fields ~ exp(i k x); with U = i u, W = w, S_xz = i s,
    // S_zz = sigma (normal load) or U = u, W = i w, S_xz = s, S_zz = i sigma (tangential)
    // the equations are real.
    let lam = 2.0 * nu / (1.0 - 2.0 * nu);
    let m = lam + 2.0;
    let sg = if normal { 1.0 } else { -1.0 };
    let deriv = |y: [f64; 4]| {
        let [u, w, s, sig] = y;
        let wp = (sig + sg * lam * u) / m;
        [s - sg * w, wp, m * u - sg * lam * wp, sg * s]
    };
    let steps = 4000;
    let dz = t / steps as f64;
    let propagate = |mut y: [f64; 4]| {
        let add = |a: [f64; 4], b: [f64; 4], f: f64| std::array::from_fn(|i| a[i] + f * b[i]);
        for _ in 0..steps {
            let k1 = deriv(y);
            let k2 = deriv(add(y, k1, 0.5 * dz));
            let k3 = deriv(add(y, k2, 0.5 * dz));
            let k4 = deriv(add(y, k3, dz));
            y = std::array::from_fn(|i| {
                y[i] + dz / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            });
        }
        y
    };
    // Surface tractions: S_zz(0) = -p, S_xz(0) = -q.
    let load = if normal {
        [0.0, 0.0, 0.0, -1.0]
    } else {
        [0.0, 0.0, -1.0, 0.0]
    };
    let base = propagate(load);
    let eu = propagate([1.0, 0.0, 0.0, 0.0]);
    let ew = propagate([0.0, 1.0, 0.0, 0.0]);
    // Solve [eu ew] (u0, w0) = -base on the displacement rows.
    let det = eu[0] * ew[1] - ew[0] * eu[1];
    let u0 = (-base[0] * ew[1] + ew[0] * base[1]) / det;
    let w0 = (-eu[0] * base[1] + base[0] * eu[1]) / det;
    (u0, w0)
}

#[test]
fn layer_factors_match_the_transfer_matrix_and_have_both_limits() {
    for nu in [0.3, 0.48] {
        let c0 = 1.0 - nu; // G k C of the half-space, normal and longitudinal
        let cc = 0.5 * (1.0 - 2.0 * nu); // coupling
        for t in [0.05, 0.4, 1.0, 2.5] {
            let f = LayerFactors::at(t, nu);
            let (u, w) = layer_by_transfer_matrix(t, nu, true);
            assert!((w / c0 - f.normal).abs() < 1e-8, "nu {nu} t {t}: {w} {f:?}");
            // p -> u_x is +i (1 - 2 nu) / (2 G k) times the factor.
            assert!(
                (u / cc - f.coupling).abs() < 1e-8,
                "nu {nu} t {t}: {u} {f:?}"
            );
            let (u, _) = layer_by_transfer_matrix(t, nu, false);
            assert!(
                (u / c0 - f.longitudinal).abs() < 1e-8,
                "nu {nu} t {t}: {u} {f:?}"
            );
        }
        // Half-space limit.
        let f = LayerFactors::at(25.0, nu);
        assert_eq!(f.normal, 1.0);
        let f = LayerFactors::at(19.9, nu);
        assert!((f.normal - 1.0).abs() < 1e-12 && (f.coupling - 1.0).abs() < 1e-12);
        // Thin-layer limit: C_zz -> h / M, C_LL, C_TT -> h / G.
        let t = 1e-4;
        let f = LayerFactors::at(t, nu);
        let slope = (1.0 - 2.0 * nu) / (2.0 * (1.0 - nu) * (1.0 - nu));
        assert!((f.normal / t / slope - 1.0).abs() < 1e-3, "{f:?}");
        assert!((f.longitudinal / t * (1.0 - nu) - 1.0).abs() < 1e-6);
        assert!((f.transverse / t - 1.0).abs() < 1e-6);
        assert!(f.coupling.abs() < 1e-6);
    }
}

fn point_response(m: &HalfSpace, i: usize, j: usize) -> Vec<f64> {
    let g = *m.grid();
    let mut p = vec![0.0; g.len()];
    p[j * g.nx + i] = 1.0 / g.cell_area();
    m.normal_displacement(&p)
}

#[test]
fn a_thick_layer_is_the_half_space() {
    let g = Grid::covering(0.024, 0.024, 32, 32);
    let half = HalfSpace::new(g, 1.2e6, 0.48);
    let layer = HalfSpace::bonded_layer(g, 1.2e6, 0.48, 1e3);
    let (a, b) = (
        point_response(&half, 10, 20),
        point_response(&layer, 10, 20),
    );
    let peak = a.iter().cloned().fold(0.0, f64::max);
    let diff = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(diff < 1e-5 * peak, "{diff} vs {peak}");
    // Tangential kernels and the coupling too.
    let mut q = vec![0.0; g.len()];
    q[20 * 32 + 10] = 1.0 / g.cell_area();
    let z = vec![0.0; g.len()];
    let (da, db) = (
        half.displacement(&q, &z, &q),
        layer.displacement(&q, &z, &q),
    );
    for (x, y) in [(&da.ux, &db.ux), (&da.uy, &db.uy), (&da.uz, &db.uz)] {
        let peak = x.iter().map(|v| v.abs()).fold(0.0, f64::max);
        let diff = x
            .iter()
            .zip(y)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        assert!(diff < 1e-5 * peak, "{diff} vs {peak}");
    }
}

#[test]
fn layer_kernel_matches_an_independent_hankel_transform() {
    // u_z(r) per newton of a point load on a 4 mm layer (E = 1.2 MPa, nu = 0.48) bonded to
    // a rigid base, from the inverse Hankel transform of the closed-form compliance done
    // independently (mpmath quadosc, 25 digits), against the half-space's
    // (1 - nu^2) / (pi E r).
    let (e, nu) = (1.2e6, 0.48);
    let g = Grid::covering(0.024, 0.024, 64, 64);
    let m = HalfSpace::bonded_layer(g, e, nu, 0.004);
    let u = point_response(&m, 16, 32);
    for (cells, reference) in [
        (8, 1.485913452e-6),
        (16, -4.506368206e-6),
        (32, -6.912529224e-7),
    ] {
        let r = cells as f64 * g.dx;
        let half = (1.0 - nu * nu) / (PI * e * r);
        let v = u[32 * 64 + 16 + cells];
        assert!(
            (v - reference).abs() < 3e-3 * half,
            "r {r}: {v} vs {reference} (half-space {half})"
        );
    }
    // Far out the layer's surface bulges (negative depth) instead of sinking as 1/r.
    assert!(u[32 * 64 + 16 + 32] < 0.0);
}

#[test]
fn a_wide_uniform_load_compresses_the_layer_like_a_winkler_bed() {
    // The k = 0 limit: a load much wider than the layer compresses it by p h / M, with the
    // constrained modulus M = 2 G (1 - nu) / (1 - 2 nu), where a half-space would sink
    // without bound. nu = 0.3 keeps the edge zone (a few thicknesses) small.
    let (e, nu, h) = (1.2e6, 0.3, 0.001);
    let g = Grid::covering(0.024, 0.024, 64, 64);
    let m = HalfSpace::bonded_layer(g, e, nu, h);
    let u = m.normal_displacement(&vec![1e4; g.len()]);
    let modulus = e / (1.0 + nu) * (1.0 - nu) / (1.0 - 2.0 * nu);
    let winkler = 1e4 * h / modulus;
    let centre = u[32 * 64 + 32];
    assert!(
        (centre / winkler - 1.0).abs() < 0.01,
        "{centre} vs {winkler}"
    );
}

/// Stiffness of a rigid flat circular punch of radius `a` on a bonded layer of thickness
/// `h`, relative to the half-space's `2 a E*`, from the layer's normal factor alone: the
/// Fredholm equation of the second kind of the axisymmetric punch (Lebedev and Ufliand's
/// reduction; the pressure is written p(r) = -(1/r) d/dr int_r^a t phi(t) / sqrt(t^2 - r^2)
/// dt, i.e. its Hankel transform is int_0^a phi(t) cos(k t) dt),
/// phi(t) - (1/pi) int_0^a [M(t - s) + M(t + s)] phi(s) ds = 1, with
/// M(x) = int_0^inf (1 - N(k h)) cos(k x) dk; the stiffness ratio is the mean of phi.
fn punch_stiffness_factor(a: f64, h: f64, nu: f64) -> f64 {
    let quad_k = gauss_legendre(20.0 / h, 96);
    let kernel = |x: f64| -> f64 {
        quad_k
            .iter()
            .map(|&(k, w)| w * (1.0 - LayerFactors::at(k * h, nu).normal) * (k * x).cos())
            .sum()
    };
    let nodes = gauss_legendre(a, 6);
    let n = nodes.len();
    // Dense system (I - K) phi = 1, by Gaussian elimination.
    let mut mat = vec![vec![0.0; n + 1]; n];
    for (i, &(t, _)) in nodes.iter().enumerate() {
        for (j, &(s, w)) in nodes.iter().enumerate() {
            mat[i][j] = -w / PI * (kernel(t - s) + kernel(t + s));
        }
        mat[i][i] += 1.0;
        mat[i][n] = 1.0;
    }
    for c in 0..n {
        let piv = (c..n)
            .max_by(|&x, &y| mat[x][c].abs().total_cmp(&mat[y][c].abs()))
            .unwrap();
        mat.swap(c, piv);
        let pivot = mat[c].clone();
        for (r, row) in mat.iter_mut().enumerate() {
            if r != c {
                let f = row[c] / pivot[c];
                for (x, p) in row[c..].iter_mut().zip(&pivot[c..]) {
                    *x -= f * p;
                }
            }
        }
    }
    let phi: Vec<f64> = (0..n).map(|i| mat[i][n] / mat[i][i]).collect();
    nodes
        .iter()
        .zip(&phi)
        .map(|(&(_, w), p)| w * p)
        .sum::<f64>()
        / a
}

#[test]
fn a_wide_flat_punch_is_stiffer_on_the_layer_by_the_predicted_factor() {
    let (e, nu, h, a) = (1.2e6, 0.48, 0.004, 0.006);
    let g = Grid::covering(0.024, 0.024, 64, 64);
    let relief: Vec<f64> = (0..g.len())
        .map(|k| {
            let (x, y) = (g.x(k % 64), g.y(k / 64));
            if x.hypot(y) <= a { 0.0 } else { f64::INFINITY }
        })
        .collect();
    let force = 3.0;
    let d_half = HalfSpace::new(g, e, nu)
        .solve(&relief, force, 1e-6, 500)
        .contact
        .approach;
    let d_layer = HalfSpace::bonded_layer(g, e, nu, h)
        .solve(&relief, force, 1e-6, 500)
        .contact
        .approach;
    // The half-space punch itself: F = 2 a E* d (a staircase disc of 16-cell radius).
    let e_star = e / (1.0 - nu * nu);
    let sneddon = force / (2.0 * a * e_star);
    assert!(
        (d_half / sneddon - 1.0).abs() < 0.03,
        "{d_half} vs {sneddon}"
    );
    let measured = d_half / d_layer;
    let predicted = punch_stiffness_factor(a, h, nu);
    println!(
        "punch a/h = {}: stiffness factor {measured:.4}, predicted {predicted:.4}",
        a / h
    );
    assert!(predicted > 1.5, "{predicted}");
    assert!(
        (measured / predicted - 1.0).abs() < 0.03,
        "measured {measured} vs predicted {predicted}"
    );
}

#[test]
fn a_tangential_load_sinks_the_surface_ahead_of_it() {
    // Cerruti with z into the solid: u_z = +(1 - 2 nu) Q x / (4 pi G r^2).
    let (e, nu) = (1.2e6, 0.3);
    let g = Grid::covering(0.024, 0.024, 64, 64);
    let shear = e / (2.0 * (1.0 + nu));
    for m in [
        HalfSpace::new(g, e, nu),
        HalfSpace::bonded_layer(g, e, nu, 0.004),
    ] {
        let mut q = vec![0.0; g.len()];
        q[32 * 64 + 32] = 1.0 / g.cell_area();
        let z = vec![0.0; g.len()];
        let d = m.displacement(&z, &q, &z);
        let (ahead, behind) = (d.uz[32 * 64 + 36], d.uz[32 * 64 + 28]);
        let r = 4.0 * g.dx;
        let cerruti = (1.0 - 2.0 * nu) / (4.0 * PI * shear * r);
        assert!(ahead > 0.0 && (behind + ahead).abs() < 1e-9 * ahead);
        if m.thickness().is_infinite() {
            assert!((ahead / cerruti - 1.0).abs() < 0.01, "{ahead} vs {cerruti}");
        } else {
            // 1.5 mm from the load on a 4 mm layer: still close to the half-space.
            assert!((ahead / cerruti - 1.0).abs() < 0.3, "{ahead} vs {cerruti}");
        }
        // And reciprocity: a pressure pulls the surface inward, u_x < 0 at x > 0.
        let d = m.displacement(&q, &z, &z);
        assert!(d.ux[32 * 64 + 36] < 0.0 && d.ux[32 * 64 + 28] > 0.0);
    }
}

#[test]
fn winkler_solve_inverts_force_at() {
    let relief = [0.0, 1e-4, 2e-4, 5e-4, f64::INFINITY];
    let w = WinklerLayer { modulus: 1e9 };
    for f in [0.01, 0.5, 3.0] {
        let s = w.solve(&relief, 1e-6, f);
        assert!((w.force_at(&relief, 1e-6, s.approach) / f - 1.0).abs() < 1e-12);
        assert_eq!(s.pressure[4], 0.0);
    }
}

#[test]
fn the_window_and_real_transforms_agree_with_the_whole_grid_reference() {
    // The fast paths (the solve on the footprint's box, real-to-complex transforms, one
    // transform for proportional tractions) against the unoptimized whole-grid complex FFTs
    // of `reference.rs`, on the same kernels: the same iterates up to rounding.
    let (e, nu) = (1.2e6, 0.48);
    let g = Grid::covering(0.024, 0.024, 64, 64);
    for m in [
        HalfSpace::new(g, e, nu),
        HalfSpace::bonded_layer(g, e, nu, 0.004),
    ] {
        let slow = reference::Reference::new(&m);
        // An off-centre paraboloid cut off at a radius (a footprint far from the grid's
        // centre) and a rectangle punch touching the grid's edge.
        let bowl: Vec<f64> = (0..g.len())
            .map(|k| {
                let (x, y) = (g.x(k % 64) - 0.004, g.y(k / 64) + 0.003);
                let r2 = x * x + y * y;
                if r2 < 0.005f64.powi(2) {
                    r2 / 0.01
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        let punch: Vec<f64> = (0..g.len())
            .map(|k| {
                let (x, y) = (g.x(k % 64), g.y(k / 64));
                if x > 0.006 && y.abs() < 0.003 {
                    0.0
                } else {
                    f64::INFINITY
                }
            })
            .collect();
        for relief in [bowl, punch] {
            let (a, b) = (
                m.solve(&relief, 2.0, 1e-6, 300),
                slow.solve(&relief, 2.0, 1e-6, 300),
            );
            assert_eq!(a.iterations, b.iterations);
            let d = (a.contact.approach - b.contact.approach).abs();
            assert!(d < 1e-12 * b.contact.approach, "approach differs by {d}");
            let peak = b.contact.pressure.iter().cloned().fold(0.0, f64::max);
            for (x, y) in a.contact.pressure.iter().zip(&b.contact.pressure) {
                assert!((x - y).abs() < 1e-9 * peak, "{x} vs {y}");
            }
            // Displacements: the general three-load form and the proportional one.
            let p = &b.contact.pressure;
            let c = [0.3, -0.5];
            let (qx, qy): (Vec<f64>, Vec<f64>) = p.iter().map(|v| (v * c[0], v * c[1])).unzip();
            let want = slow.displacement(p, &qx, &qy);
            let u_peak = want.uz.iter().map(|v| v.abs()).fold(0.0, f64::max);
            let (general, proportional) = (
                m.displacement(p, &qx, &qy),
                m.displacement_of_pressure(p, c),
            );
            for got in [&general, &proportional] {
                for (x, y) in [
                    (&got.uz, &want.uz),
                    (&got.ux, &want.ux),
                    (&got.uy, &want.uy),
                ] {
                    let d = x
                        .iter()
                        .zip(y)
                        .map(|(x, y)| (x - y).abs())
                        .fold(0.0, f64::max);
                    assert!(
                        d < 1e-12 * u_peak,
                        "displacement differs by {d} of {u_peak}"
                    );
                }
            }
            let d =
                a.uz.iter()
                    .zip(&slow.normal_displacement(&a.contact.pressure))
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
            assert!(d < 1e-12 * u_peak, "solver uz differs by {d}");
        }
    }
}
