use super::*;
use crate::geometry::Shape;
use nalgebra::UnitQuaternion;
use rand::SeedableRng;

fn ball(force: f64) -> Contact {
    Contact::pressed(
        Shape::Sphere { radius: 0.004 },
        UnitQuaternion::identity(),
        [0.0, 0.0],
        force,
    )
}

#[test]
fn hertz_ball_scaling_and_magnitude() {
    // Hertz: d = (9 F^2 / (16 R E*^2))^(1/3), so F ~ d^(3/2), on a gel much thicker than
    // the contact. (This test used to check the shipped gel, when it was a half-space; the
    // shipped gel is now a 4 mm layer bonded to the window, checked below.)
    let mut thick = DaimonParams::builtin();
    thick.thickness = 10.0;
    let forces = [0.5, 1.0, 2.0, 4.0];
    let m = Daimon::new(thick);
    let p = m.params();
    let e_star = p.youngs_modulus / (1.0 - p.poisson_ratio.powi(2));
    let d: Vec<f64> = forces.iter().map(|&f| m.indentation(&ball(f))).collect();
    let hertz: Vec<f64> = forces
        .iter()
        .map(|&f| (9.0 * f * f / (16.0 * 0.004 * e_star * e_star)).cbrt())
        .collect();
    for ((f, d), hertz) in forces.iter().zip(&d).zip(&hertz) {
        assert!(
            (d / hertz - 1.0).abs() < 0.03,
            "F {f} N: {d} m vs Hertz {hertz} m"
        );
    }
    let slope = (forces[3] / forces[0]).ln() / (d[3] / d[0]).ln();
    assert!((slope - 1.5).abs() < 0.04, "log F / log d slope {slope}");
    // The 4 mm layer: stiffer than Hertz already at 0.5 N (contact radius ~1 mm, a
    // quarter of the thickness) and more so as the contact widens, so F rises faster than
    // d^(3/2) (between Hertz and the thin-layer limits).
    let m = Daimon::new(DaimonParams::builtin());
    let dl: Vec<f64> = forces.iter().map(|&f| m.indentation(&ball(f))).collect();
    let ratios: Vec<f64> = dl.iter().zip(&d).map(|(l, h)| l / h).collect();
    assert!(ratios[0] < 0.9, "{ratios:?}");
    assert!(ratios.windows(2).all(|r| r[1] < r[0]), "{ratios:?}");
    let slope = (forces[3] / forces[0]).ln() / (dl[3] / dl[0]).ln();
    assert!(
        slope > 1.6 && slope < 2.5,
        "layer log F / log d slope {slope}"
    );
}

#[test]
fn force_at_indentation_inverts_indentation() {
    let m = Daimon::new(DaimonParams::builtin());
    let f = m.force_at_indentation(&ball(1.0), 0.5e-3);
    let d = m.indentation(&ball(f));
    assert!((d / 0.5e-3 - 1.0).abs() < 1e-3, "{f} N gives {d} m");
}

fn mean_abs(v: &[f32]) -> f64 {
    v.iter().map(|x| x.abs() as f64).sum::<f64>() / v.len() as f64
}

#[test]
fn peak_depth_tracks_the_indentation() {
    let m = Daimon::new(DaimonParams::builtin());
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for f in [0.5, 2.0, 6.0] {
        let field = m.field(&ball(f));
        let approach = field.solution.contact.approach;
        let peak = field.depth.iter().cloned().fold(0.0, f64::max);
        assert!(
            (peak / approach - 1.0).abs() < 0.01,
            "{f} N: peak {peak} m, approach {approach} m"
        );
        // The reported (blurred, noisy, quantized) image keeps it within a few percent.
        let obs = m.image(&field, &mut rng);
        let shown = obs.channel(0).iter().cloned().fold(0.0f32, f32::max) as f64 * 1e-3;
        assert!(
            (shown / approach - 1.0).abs() < 0.06,
            "{f} N: image peak {shown} m vs {approach} m"
        );
    }
}

#[test]
fn a_flat_punch_presses_a_flat_floor() {
    // A rigid flat face: the gel under it is pushed down uniformly by the approach.
    let m = Daimon::new(DaimonParams::builtin());
    let c = Contact::pressed(
        Shape::Cuboid {
            half_extents: [0.004, 0.004, 0.01],
        },
        UnitQuaternion::identity(),
        [0.0, 0.0],
        3.0,
    );
    let f = m.field(&c);
    let d = f.solution.contact.approach;
    let g = m.output_grid();
    for (x, y) in [(0.0, 0.0), (0.003, -0.002), (-0.0035, 0.0035)] {
        let i = ((x + 0.012) / g.dx) as usize;
        let j = ((y + 0.012) / g.dy) as usize;
        let v = f.depth[j * g.nx + i];
        assert!(
            (v / d - 1.0).abs() < 0.01,
            "depth {v} at ({x}, {y}) vs approach {d}"
        );
    }
    // Just outside the punch the gel sinks in less. Further out the bonded, nearly
    // incompressible layer bulges: the gel pressed down flows outward (about -0.15 d at
    // 3.5 mm from the edge, dying out beyond), where a half-space would still sink by
    // about half of d.
    let at = |x: f64| f.depth[(g.ny / 2) * g.nx + ((x + 0.012) / g.dx) as usize];
    assert!(at(0.0045) > 0.0 && at(0.0045) < 0.8 * d, "{}", at(0.0045));
    assert!(at(0.0075) < 0.0 && at(0.0075) > -0.25 * d, "{}", at(0.0075));
    assert!(at(0.011) > at(0.0075) && at(0.011) < 0.0, "{}", at(0.011));
}

#[test]
fn shear_points_along_the_slip() {
    let m = Daimon::new(DaimonParams::builtin());
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    for (sx, sy) in [(1e-3, 0.0), (0.0, -1e-3), (0.7e-3, 0.7e-3)] {
        let mut c = ball(3.0);
        c.slip = [sx, sy];
        c.sliding = true;
        let Observation::Daimon(o) = m.observe(&c, &mut rng) else {
            unreachable!()
        };
        let (ux, uy): (f64, f64) = (
            o.channel(1).iter().map(|&v| v as f64).sum(),
            o.channel(2).iter().map(|&v| v as f64).sum(),
        );
        let cos = (ux * sx + uy * sy) / (ux.hypot(uy) * sx.hypot(sy));
        assert!(
            cos > 0.99,
            "slip ({sx}, {sy}): mean shear ({ux}, {uy}), cos {cos}"
        );
    }
    // Sticking contacts shear along the tangential force, less than sliding ones.
    let mut stick = ball(3.0);
    stick.tangential_force = [0.5, 0.0];
    let f = m.field(&stick);
    let sum_x: f64 = f.shear_x.iter().sum();
    let mut slide = stick.clone();
    slide.sliding = true;
    let g = m.field(&slide);
    assert!(sum_x > 0.0 && g.shear_x.iter().sum::<f64>() > sum_x);
}

#[test]
fn no_contact_is_noise_only() {
    let m = Daimon::new(DaimonParams::builtin());
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let Observation::Daimon(o) = m.observe(&ball(0.0), &mut rng) else {
        unreachable!()
    };
    let p = m.params();
    // Below the paper's contact gate (|depth| mean > 0.003): the mean |depth| of the
    // noise alone is about 0.8 sigma = 0.0016 mm.
    assert!(
        mean_abs(&o.channel(0)) < 0.002,
        "{}",
        mean_abs(&o.channel(0))
    );
    let sd =
        |v: &[f32]| (v.iter().map(|x| (*x as f64).powi(2)).sum::<f64>() / v.len() as f64).sqrt();
    let s = sd(&o.channel(1));
    assert!(
        (s / p.shear_noise_mm - 1.0).abs() < 0.1,
        "shear noise {s} mm vs {}",
        p.shear_noise_mm
    );
    // A touch at the protocol's lightest grasp (1 N) is above the gate. (This used to be
    // 0.5 N "far above" it: on the half-space the 1/r sink-in spread over the whole frame;
    // on the bonded layer the mean |depth| is about 0.003-0.005 mm per newton, and a
    // 0.5 N ball gives ~0.0024 mm, below the gate.)
    let Observation::Daimon(t) = m.observe(&ball(1.0), &mut rng) else {
        unreachable!()
    };
    assert!(
        mean_abs(&t.channel(0)) > 0.0045,
        "{}",
        mean_abs(&t.channel(0))
    );
}

#[test]
fn the_far_field_of_a_5n_ball_is_down_to_the_noise_at_10_mm() {
    // On a half-space the 1/r sink-in 10 mm from a 5 N contact is ~0.1 mm, some 50 noise
    // sigmas. The bonded layer replaces it by a shallow bulge, a few sigmas deep.
    let m = Daimon::new(DaimonParams::builtin());
    let mut thick = DaimonParams::builtin();
    thick.thickness = 10.0;
    let half = Daimon::new(thick);
    let g = m.output_grid();
    let sigma = m.params().depth_noise_mm * 1e-3;
    let c = ball(5.0);
    let (fl, fh) = (m.field(&c), half.field(&c));
    // Mean over the ring of radius 10 mm (+- half a pixel).
    let ring = |v: &[f64]| {
        let (mut s, mut n) = (0.0, 0);
        for j in 0..g.ny {
            for i in 0..g.nx {
                if (g.x(i).hypot(g.y(j)) - 0.010).abs() < 0.5 * g.dx {
                    s += v[j * g.nx + i];
                    n += 1;
                }
            }
        }
        s / n as f64
    };
    let (layer, half) = (ring(&fl.depth), ring(&fh.depth));
    println!(
        "10 mm from a 5 N ball: layer {:.5} mm, half-space {:.5} mm, noise sigma {:.5} mm",
        layer * 1e3,
        half * 1e3,
        sigma * 1e3
    );
    assert!(half > 40.0 * sigma, "{half} vs {sigma}");
    assert!(
        layer < 0.0 && layer.abs() < 4.0 * sigma,
        "{layer} vs {sigma}"
    );
    assert!(layer.abs() < 0.08 * half);
}

#[test]
fn noise_is_correlated_over_the_stated_length() {
    let m = Daimon::new(DaimonParams::builtin());
    let p = m.params();
    let n = DAIMON_SIZE;
    let lag_px = p.noise_correlation_mm / (p.width * 1e3 / n as f64);
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    // Autocorrelation of the shear channel (no quantization), averaged over frames, along
    // x and y.
    let lags = [
        1usize,
        lag_px.round() as usize,
        (3.0 * lag_px).round() as usize,
    ];
    let mut acc = [0.0f64; 3];
    let mut var = 0.0;
    let frames = 8;
    for _ in 0..frames {
        let Observation::Daimon(o) = m.observe(&ball(0.0), &mut rng) else {
            unreachable!()
        };
        let v = o.channel(1);
        var += v.iter().map(|x| (*x as f64).powi(2)).sum::<f64>() / (n * n) as f64;
        for (a, &l) in acc.iter_mut().zip(&lags) {
            let (mut s, mut c) = (0.0, 0);
            for j in 0..n - l {
                for i in 0..n - l {
                    let x = v[j * n + i] as f64;
                    s += x * v[j * n + i + l] as f64 + x * v[(j + l) * n + i] as f64;
                    c += 2;
                }
            }
            *a += s / c as f64;
        }
    }
    let var = var / frames as f64;
    let rho: Vec<f64> = acc.iter().map(|a| a / frames as f64 / var).collect();
    println!(
        "noise: sd {:.5} mm (target {}), autocorrelation at 1, {}, {} px: {rho:.3?}",
        var.sqrt(),
        p.shear_noise_mm,
        lags[1],
        lags[2]
    );
    assert!((var.sqrt() / p.shear_noise_mm - 1.0).abs() < 0.05);
    // Gaussian autocorrelation exp(-(lag / length)^2): 0.99 at one pixel, 1/e at the
    // stated length, ~0 at three lengths.
    assert!(rho[0] > 0.97, "{rho:?}");
    let expect = (-(lags[1] as f64 / lag_px).powi(2)).exp();
    assert!((rho[1] - expect).abs() < 0.06, "{rho:?} vs {expect}");
    assert!(rho[2].abs() < 0.06, "{rho:?}");
}

#[test]
fn composite_has_the_policy_shape_and_shows_the_contact() {
    let m = Daimon::new(DaimonParams::builtin());
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let Observation::Daimon(o) = m.observe(&ball(3.0), &mut rng) else {
        unreachable!()
    };
    let img = m.composite(&o);
    assert_eq!(img.len(), 240 * 320 * 3);
    // The depth panel is bright at its centre (the contact) and dark at its corner.
    let px = |x: usize, y: usize| img[(y * 320 + x) * 3] as u32;
    assert!(
        px(80, 60) > 200 && px(2, 2) < 40,
        "{} {}",
        px(80, 60),
        px(2, 2)
    );
}

/// Contacts that exercise every branch of the frame: point, edge and area contacts, tilted
/// and off-centre solids, one partly off the pad, sticking and sliding tangential loads, a
/// light touch, and none.
#[test]
fn a_twist_turns_the_gel_around_the_contact() {
    // A 12 mm square pressed at 4 N, twisted counter-clockwise (seen from the object) below
    // its torsional friction: the shear circulates about the contact's centre in the
    // torque's sense, the depth barely changes, and the opposite torque mirrors it.
    let m = Daimon::new(DaimonParams::builtin());
    let pressed = Contact::pressed(
        Shape::Cuboid {
            half_extents: [0.006, 0.006, 0.01],
        },
        UnitQuaternion::identity(),
        [0.0, 0.0],
        4.0,
    );
    let (a, b) = (
        m.field(&pressed),
        m.field(&pressed.clone().with_torque(5e-3)),
    );
    let grid = m.output_grid();
    let (mut around, mut radial, mut depth_change, mut depth) = (0.0, 0.0, 0.0f64, 0.0f64);
    for j in 0..grid.ny {
        for i in 0..grid.nx {
            let k = j * grid.nx + i;
            let (x, y) = (grid.x(i), grid.y(j));
            let r = x.hypot(y);
            if !(0.001..0.006).contains(&r) {
                continue;
            }
            let (dx, dy) = (b.shear_x[k] - a.shear_x[k], b.shear_y[k] - a.shear_y[k]);
            around += (-y * dx + x * dy) / r;
            radial += (x * dx + y * dy) / r;
            depth_change = depth_change.max((b.depth[k] - a.depth[k]).abs());
            depth = depth.max(a.depth[k].abs());
        }
    }
    eprintln!("around {around:e}, radial {radial:e}, depth change {depth_change:e} of {depth:e}");
    assert!(around > 0.0, "counter-clockwise: {around}");
    assert!(
        radial.abs() < 0.05 * around,
        "no net radial shear: {radial} vs {around}"
    );
    assert!(depth_change < 0.05 * depth, "{depth_change} vs {depth}");
    let c = m.field(&pressed.with_torque(-5e-3));
    let k = (grid.ny / 2) * grid.nx + grid.nx / 2 + grid.nx / 8;
    let (plus, minus) = (b.shear_y[k] - a.shear_y[k], c.shear_y[k] - a.shear_y[k]);
    assert!(
        plus > 0.0 && (plus + minus).abs() < 1e-3 * plus,
        "{plus} {minus}"
    );
}

fn agreement_contacts() -> Vec<(&'static str, Contact)> {
    use nalgebra::Vector3;
    let id = UnitQuaternion::identity();
    let side = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2);
    let tilt = UnitQuaternion::from_euler_angles(0.3, -0.2, 0.7);
    let mut sliding = ball(3.0);
    sliding.slip = [0.4e-3, -0.9e-3];
    sliding.sliding = true;
    let mut sticking = ball(2.0);
    sticking.tangential_force = [0.3, 0.5];
    vec![
        ("none", ball(0.0)),
        ("light ball", ball(0.2)),
        (
            "off-centre ball",
            Contact::pressed(Shape::Sphere { radius: 0.004 }, id, [0.001, -0.002], 3.0),
        ),
        (
            "cylinder",
            Contact::pressed(
                Shape::Cylinder {
                    radius: 0.004,
                    half_length: 0.015,
                },
                side,
                [0.0, 0.0],
                3.0,
            ),
        ),
        (
            "square",
            Contact::pressed(
                Shape::Cuboid {
                    half_extents: [0.006, 0.006, 0.01],
                },
                id,
                [0.0, 0.0],
                3.0,
            ),
        ),
        (
            "tilted ring",
            Contact::pressed(
                Shape::Ring {
                    outer_radius: 0.006,
                    inner_radius: 0.004,
                    half_length: 0.01,
                },
                UnitQuaternion::from_euler_angles(0.05, 0.0, 0.0),
                [-0.002, 0.001],
                4.0,
            ),
        ),
        (
            "tilted prism",
            Contact::pressed(
                Shape::Prism {
                    vertices: vec![[-0.004, -0.003], [0.005, -0.002], [0.0, 0.005]],
                    half_length: 0.008,
                },
                tilt,
                [0.002, 0.0],
                2.5,
            ),
        ),
        (
            "ellipsoid off the edge",
            Contact::pressed(
                Shape::Ellipsoid {
                    semi_axes: [0.006, 0.003, 0.004],
                },
                tilt,
                [0.011, -0.004],
                1.5,
            ),
        ),
        ("sliding ball", sliding),
        ("sticking ball", sticking.clone()),
        // Twisted near its torsional friction: partial slip from the rim.
        ("twisted ball", sticking.with_torque(2.0e-3)),
    ]
}

#[test]
fn the_fast_frame_agrees_with_the_unoptimized_one_within_the_quantization_step() {
    let m = Daimon::new(DaimonParams::builtin());
    let slow = reference::ReferenceDaimon::new(&m);
    let step = m.params().depth_step_mm as f32;
    for (name, c) in agreement_contacts() {
        let (fast, refr) = (m.field(&c), slow.field(&c));
        // The solve: the same iterations and, up to the rounding of the transforms, the
        // same pressure and approach.
        assert_eq!(fast.solution.iterations, refr.solution.iterations, "{name}");
        let (a, b) = (
            fast.solution.contact.approach,
            refr.solution.contact.approach,
        );
        assert!(
            (a - b).abs() <= 1e-9 * b.abs(),
            "{name}: approach {a} vs {b}"
        );
        let max_diff = |x: &[f64], y: &[f64]| {
            x.iter()
                .zip(y)
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max)
        };
        let p_peak = refr
            .solution
            .contact
            .pressure
            .iter()
            .cloned()
            .fold(0.0, f64::max);
        let dp = max_diff(
            &fast.solution.contact.pressure,
            &refr.solution.contact.pressure,
        );
        assert!(
            dp <= 1e-9 * p_peak.max(1.0),
            "{name}: pressure {dp} Pa of {p_peak}"
        );
        // The noise-free field on the output grid, to a millionth of the quantization step.
        let tol_m = 1e-6 * step as f64 * 1e-3;
        for (what, x, y) in [
            ("solver uz", &fast.solution.uz, &refr.solution.uz),
            ("depth", &fast.depth, &refr.depth),
            ("shear x", &fast.shear_x, &refr.shear_x),
            ("shear y", &fast.shear_y, &refr.shear_y),
        ] {
            let d = max_diff(x, y);
            assert!(d <= tol_m, "{name}: {what} differs by {d} m");
        }
        // The observation, through the thread's buffers, from the same noise stream: shear to
        // f32 rounding, depth to at most one quantization step, and that only where the
        // rounding of the two paths falls on opposite sides of a step's midpoint.
        let mut rng_fast = ChaCha8Rng::seed_from_u64(21);
        let mut rng_slow = ChaCha8Rng::seed_from_u64(21);
        let Observation::Daimon(o) = m.observe(&c, &mut rng_fast) else {
            unreachable!()
        };
        let r = slow.image(&refr, &mut rng_slow);
        println!("{name}: {} iterations", fast.solution.iterations);
        assert_same_observation(name, &o, &r, step);
        // Both paths leave the noise stream in the same place.
        assert_eq!(rng_fast.get_word_pos(), rng_slow.get_word_pos(), "{name}");
    }
}

#[test]
fn the_shipped_solver_tolerance_leaves_the_depth_within_a_tenth_of_its_step() {
    // The solve stops at a relative complementarity error (`solver_tolerance`); what that
    // leaves in the output, against a solve run to 1e-9, must stay well inside the output's
    // resolution: the depth within a tenth of the quantization step, the shear within a
    // twentieth of its noise (at 1e-4: 0.065 um and 0.033 um at most; looser tolerances,
    // measured in docs/speed.md, reach half a step).
    let m = Daimon::new(DaimonParams::builtin());
    let mut tight = DaimonParams::builtin();
    tight.solver_tolerance = 1e-9;
    tight.solver_max_iterations = 5000;
    let tight = Daimon::new(tight);
    let p = m.params();
    let max_um = |x: &[f64], y: &[f64]| {
        x.iter()
            .zip(y)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
            * 1e6
    };
    for (name, c) in agreement_contacts() {
        let (a, b) = (m.field(&c), tight.field(&c));
        let depth = max_um(&a.depth, &b.depth);
        let shear = max_um(&a.shear_x, &b.shear_x).max(max_um(&a.shear_y, &b.shear_y));
        println!(
            "{name}: {} iterations (to 1e-9: {}); depth within {depth:.4} um, shear {shear:.4} um",
            a.solution.iterations, b.solution.iterations
        );
        assert!(
            depth <= 0.1 * p.depth_step_mm * 1e3,
            "{name}: depth {depth} um"
        );
        assert!(
            shear <= 0.05 * p.shear_noise_mm * 1e3,
            "{name}: shear {shear} um"
        );
    }
}

#[test]
fn observe_is_image_of_field() {
    // The thread-buffer path of `observe` (the solver grid's fields resampled and blurred in
    // one operator, `optics.rs`) and the public `image(field(..))` (resampled, clamped, then
    // blurred) are one frame up to f32 rounding, from the same noise stream.
    let m = Daimon::new(DaimonParams::builtin());
    let step = m.params().depth_step_mm as f32;
    for (name, c) in agreement_contacts() {
        let mut a = ChaCha8Rng::seed_from_u64(5);
        let mut b = ChaCha8Rng::seed_from_u64(5);
        let Observation::Daimon(o) = m.observe(&c, &mut a) else {
            unreachable!()
        };
        assert_same_observation(name, &o, &m.image(&m.field(&c), &mut b), step);
        assert_eq!(a.get_word_pos(), b.get_word_pos(), "{name}");
    }
}

#[test]
fn observe_is_image_of_field_on_other_grids_and_blurs() {
    // The one-operator optics on solver grids without a period the vectorized pass takes (61
    // cells; 48 cells, 3 onto 14 pixels) or with another one (128 cells, 4 onto 7 pixels), and
    // with no blur or a wide one: the same frame as resampling, clamping, then blurring.
    let contacts = agreement_contacts();
    for (cells, blur) in [(61, 1.0), (48, 0.0), (48, 2.5), (128, 1.0)] {
        let mut p = DaimonParams::builtin();
        p.solver_cells = cells;
        p.blur_px = blur;
        let m = Daimon::new(p);
        let step = m.params().depth_step_mm as f32;
        for (name, c) in contacts.iter().take(5) {
            let mut a = ChaCha8Rng::seed_from_u64(9);
            let mut b = ChaCha8Rng::seed_from_u64(9);
            let Observation::Daimon(o) = m.observe(c, &mut a) else {
                unreachable!()
            };
            let label = format!("{name}, {cells} cells, blur {blur} px");
            assert_same_observation(&label, &o, &m.image(&m.field(c), &mut b), step);
        }
    }
}

/// Two observations of one contact from the same noise stream, computed in another order:
/// the shear to f32 rounding, the depth to at most one quantization `step` (mm), and that
/// only on the few pixels where the two roundings fall on opposite sides of a step's
/// midpoint.
fn assert_same_observation(name: &str, o: &DaimonObservation, r: &DaimonObservation, step: f32) {
    let (mut flips, mut worst_depth, mut worst_shear) = (0, 0.0f32, 0.0f32);
    for (k, (x, y)) in o.image.iter().zip(&r.image).enumerate() {
        let d = (x - y).abs();
        if k % 3 == 0 {
            worst_depth = worst_depth.max(d);
            flips += usize::from(d > 0.0);
        } else {
            worst_shear = worst_shear.max(d);
        }
    }
    println!(
        "{name}: depth differs on {flips} of {} px (max {worst_depth} mm), shear by at most \
         {worst_shear} mm",
        o.image.len() / 3
    );
    assert!(
        worst_depth <= step * 1.0001,
        "{name}: depth {worst_depth} mm"
    );
    assert!(flips <= 50, "{name}: {flips} px differ");
    assert!(worst_shear <= 1e-6, "{name}: shear {worst_shear} mm");
}
