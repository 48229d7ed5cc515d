use super::*;
use crate::geometry::Shape;
use nalgebra::UnitQuaternion;
use rand::SeedableRng;

#[test]
fn dipole_field_falls_as_inverse_cube() {
    let m = Vector3::new(0.0, 0.0, 1e-2);
    let origin = Vector3::zeros();
    for dir in [Vector3::z(), Vector3::new(1.0, 0.3, -0.4).normalize()] {
        let b1 = dipole_field(&m, &origin, &(dir * 0.005)).norm();
        let b2 = dipole_field(&m, &origin, &(dir * 0.010)).norm();
        assert!((b1 / b2 - 8.0).abs() < 1e-9, "ratio {}", b1 / b2);
    }
    // On the axis: B = mu0/(4 pi) 2 m / r^3.
    let on_axis = dipole_field(&m, &origin, &(Vector3::z() * 0.005));
    assert!((on_axis.z - 1e-7 * 2.0 * 1e-2 / 0.005f64.powi(3)).abs() < 1e-12);
}

#[test]
fn rest_field_is_in_the_published_range() {
    // Published range (docs/physics.md, eFlesh): z about 7,000 to 12,000 uT at each chip,
    // x and y up to a few thousand.
    let m = EFlesh::new(EFleshParams::builtin());
    let rest = m.rest_field_ut();
    for c in 0..MAGNETOMETERS {
        let (x, y, z) = (rest[3 * c], rest[3 * c + 1], rest[3 * c + 2]);
        assert!(
            (6_000.0..=13_000.0).contains(&z.abs()),
            "chip {c}: z {z} uT"
        );
        assert!(
            x.abs() < 5_000.0 && y.abs() < 5_000.0,
            "chip {c}: x {x}, y {y} uT"
        );
    }
}

#[test]
fn winkler_ball_force_grows_as_indentation_squared() {
    // A ball on a bed of springs: F = k pi R d^2 while the contact stays on the pad.
    let m = EFlesh::new(EFleshParams::builtin());
    let c = Contact::pressed(
        Shape::Sphere { radius: 0.006 },
        UnitQuaternion::identity(),
        [0.0, 0.0],
        1.0,
    );
    let d: Vec<f64> = [0.25e-3, 0.5e-3, 1.0e-3].to_vec();
    let f: Vec<f64> = d.iter().map(|&d| m.force_at_indentation(&c, d)).collect();
    let slope = (f[2] / f[0]).ln() / (d[2] / d[0]).ln();
    assert!((slope - 2.0).abs() < 0.05, "slope {slope}");
    let k = m.params().flesh_modulus / m.params().flesh_thickness;
    let closed = k * std::f64::consts::PI * 0.006 * d[1] * d[1];
    assert!(
        (f[1] / closed - 1.0).abs() < 0.05,
        "{} N vs {closed} N",
        f[1]
    );
}

#[test]
fn no_contact_reads_noise_only() {
    let m = EFlesh::new(EFleshParams::builtin());
    let c = Contact::pressed(
        Shape::Sphere { radius: 0.004 },
        UnitQuaternion::identity(),
        [0.0, 0.0],
        0.0,
    );
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut sum_sq = [0.0; EFLESH_CHANNELS];
    let n = 400;
    for _ in 0..n {
        let Observation::EFlesh(o) = m.observe(&c, &mut rng) else {
            unreachable!()
        };
        for (s, v) in sum_sq.iter_mut().zip(o.field_ut) {
            *s += (v as f64).powi(2);
        }
    }
    for (ch, s) in sum_sq.iter().enumerate() {
        let rms = (s / n as f64).sqrt();
        let axis = ch % 3;
        let sd = m.params().noise_ut[axis];
        let step = if axis == 2 {
            m.params().step_z_ut
        } else {
            m.params().step_xy_ut
        };
        // Noise plus quantization error (uniform, step / sqrt 12), nothing else.
        let expect = (sd * sd + step * step / 12.0).sqrt();
        assert!(
            rms < 1.5 * expect + 0.5 * step,
            "channel {ch}: rms {rms} uT vs {expect}"
        );
    }
}

#[test]
fn pressing_moves_the_field_by_hundreds_of_microtesla() {
    let m = EFlesh::new(EFleshParams::builtin());
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut last = 0.0;
    for f in [0.5, 2.0, 8.0] {
        let c = Contact::pressed(
            Shape::Sphere { radius: 0.004 },
            UnitQuaternion::identity(),
            [0.0, 0.0],
            f,
        );
        let Observation::EFlesh(o) = m.observe(&c, &mut rng) else {
            unreachable!()
        };
        let peak = o.field_ut.iter().fold(0.0f32, |a, v| a.max(v.abs())) as f64;
        println!("{f} N: peak change {peak} uT");
        assert!(peak > last, "{f} N: peak change {peak} uT not above {last}");
        last = peak;
    }
    // Published range (docs/physics.md, eFlesh): changes of about 84 uT at light load up
    // to thousands at heavy load.
    assert!(
        (300.0..20_000.0).contains(&last),
        "peak change at 8 N: {last} uT"
    );
}

/// A ball of `radius` pressed with `force` at `at` (pad x, y; m).
fn ball(radius: f64, at: [f64; 2], force: f64) -> Contact {
    Contact::pressed(
        Shape::Sphere { radius },
        UnitQuaternion::identity(),
        at,
        force,
    )
}

/// The noise-free change of chip `c`'s (Bx, By, Bz) under `contact` (uT).
fn change(m: &EFlesh, contact: &Contact, c: usize) -> Vector3<f64> {
    let s = m.state(contact);
    Vector3::from_fn(|i, _| (s.field[3 * c + i] - m.rest[3 * c + i]) * 1e6)
}

#[test]
fn a_contact_beside_a_chip_reads_on_bx_with_the_side_s_sign() {
    // A magnet centred over its chip: a contact 3 mm to +x and one 3 mm to -x move its Bx
    // in opposite directions (the magnet moves and tilts with the material), by a fair part
    // of the Bz change, not by the small amount the far neighbours contribute.
    let mut p = EFleshParams::builtin();
    p.magnet_offsets = vec![[0.0, 0.0]; MAGNETOMETERS];
    let centred = EFlesh::new(p);
    let plus = change(&centred, &ball(0.004, [0.003, 0.0], 2.0), 0);
    let minus = change(&centred, &ball(0.004, [-0.003, 0.0], 2.0), 0);
    println!("centred: +3 mm {plus:?}, -3 mm {minus:?} uT");
    assert!(plus.x * minus.x < 0.0, "+3 mm {plus:?}, -3 mm {minus:?}");
    for d in [plus, minus] {
        assert!(d.x.abs() > 0.1 * d.z.abs(), "{d:?}");
    }
    // With the shipped hand-placement offsets the two sides no longer mirror each other:
    // the Bx / Bz ratio of the centre chip differs between them, so the reading tells
    // the side (a magnet moving straight down would give one ratio for both).
    let shipped = EFlesh::new(EFleshParams::builtin());
    let plus = change(&shipped, &ball(0.004, [0.003, 0.0], 2.0), 0);
    let minus = change(&shipped, &ball(0.004, [-0.003, 0.0], 2.0), 0);
    let (rp, rm) = (plus.x / plus.z, minus.x / minus.z);
    println!("shipped: +3 mm {plus:?} (Bx/Bz {rp:.3}), -3 mm {minus:?} (Bx/Bz {rm:.3})");
    assert!(
        (rp - rm).abs() > 0.2 * rp.abs().max(rm.abs()),
        "{rp} vs {rm}"
    );
}

#[test]
fn a_contact_moving_away_decays_as_the_elastic_field_does() {
    // A small ball walked away from the centre chip along +y: the centre magnet's motion
    // follows the layer's point-force field (a 0.3 N ball is nearly a point force at the
    // magnet's depth), algebraic in the distance, with no Gaussian dead zone.
    let m = EFlesh::new(EFleshParams::builtin());
    let p = m.params();
    let layer = Layer {
        thickness: p.flesh_thickness,
        shear_modulus: p.flesh_modulus / (2.0 * (1.0 + p.flesh_poisson)),
        poisson: p.flesh_poisson,
    };
    let magnet = m.magnets[0];
    let depth = -magnet.z;
    let force = 0.3;
    let mut last = f64::INFINITY;
    let mut at = Vec::new();
    for s in [0.0, 2e-3, 4e-3, 6e-3, 8e-3] {
        let state = m.state(&ball(0.001, [0.0, s], force));
        let moved = state.magnet_displacement[0].norm();
        let u = layer.displacement(magnet.x, magnet.y - s, depth)[0];
        let point = force * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]).sqrt();
        println!(
            "{:.0} mm: {moved:.3e} m, point force {point:.3e} m",
            s * 1e3
        );
        assert!(
            (moved / point - 1.0).abs() < 0.1,
            "{s} m: {moved:e} vs {point:e}"
        );
        assert!(moved < last, "{s} m: {moved:e} not below {last:e}");
        last = moved;
        at.push(moved);
    }
    // From 4 to 8 mm the motion falls by a factor of a few; a Gaussian spread as wide as
    // the magnet's depth would fall by 10^3 or more.
    let ratio = at[4] / at[2];
    assert!(ratio > 0.05, "8 mm / 4 mm: {ratio}");
}

#[test]
fn a_tangential_load_moves_the_magnets_sideways_and_turns_bx_by() {
    // The same press with and without a tangential load along +x (sticking, below the
    // friction limit): the difference is the tangential load's own.
    let m = EFlesh::new(EFleshParams::builtin());
    let pressed = ball(0.004, [0.0, 0.0], 2.0);
    let sheared = Contact {
        tangential_force: [0.8, 0.0],
        ..pressed.clone()
    };
    let (a, b) = (m.state(&pressed), m.state(&sheared));
    let d = b.magnet_displacement[0] - a.magnet_displacement[0];
    println!("magnet 0 moved by {d:?} m");
    // Along the load, and far more sideways than up or down.
    assert!(
        d.x > 0.0 && d.x > 5.0 * d.z.abs() && d.x > 5.0 * d.y.abs(),
        "{d:?}"
    );
    let (mut lateral, mut normal) = (0.0, 0.0);
    for c in 0..MAGNETOMETERS {
        let db = Vector3::from_fn(|i, _| (b.field[3 * c + i] - a.field[3 * c + i]) * 1e6);
        println!("chip {c}: {db:?} uT");
        lateral += db.x.abs() + db.y.abs();
        normal += db.z.abs();
        if c == 0 {
            assert!(db.x.abs() > 3.0 * db.z.abs(), "chip 0: {db:?}");
        }
    }
    assert!(
        lateral > 2.0 * normal,
        "Bx+By {lateral} uT vs Bz {normal} uT"
    );
}

#[test]
fn a_twist_turns_the_magnets_around_the_contact() {
    // A wide, flat press over the centre chip, with and without a torque about the pad
    // normal (counter-clockwise seen from the object, below the contact's torsional
    // friction): the four outer magnets move around the centre in the torque's sense,
    // sideways far more than up or down; the centre magnet, 0.7 mm off the axis, least.
    let m = EFlesh::new(EFleshParams::builtin());
    let p = m.params().clone();
    let pressed = Contact::pressed(
        Shape::Cylinder {
            radius: 0.008,
            half_length: 0.005,
        },
        UnitQuaternion::identity(),
        [0.0, 0.0],
        4.0,
    );
    let twisted = pressed.clone().with_torque(0.004);
    let (a, b) = (m.state(&pressed), m.state(&twisted));
    let mut outer = 0.0;
    for (i, chip) in p.magnetometers.iter().enumerate() {
        let d = b.magnet_displacement[i] - a.magnet_displacement[i];
        let [ox, oy] = p.magnet_offsets[i];
        let (x, y) = (chip[0] + ox, chip[1] + oy);
        let r = x.hypot(y);
        println!("magnet {i} at ({x:.4}, {y:.4}) moved by {d:?} m");
        if r < 0.003 {
            continue;
        }
        // Along +z x r: counter-clockwise.
        let around = (-y * d.x + x * d.y) / r;
        assert!(around > 0.0, "magnet {i}: {d:?}");
        assert!(around > 5.0 * d.z.abs(), "magnet {i}: {d:?}");
        outer += around;
    }
    let centre = (b.magnet_displacement[0] - a.magnet_displacement[0]).norm();
    assert!(
        centre < 0.3 * outer / 4.0,
        "centre {centre:e} vs outer {outer:e}"
    );
    // The opposite twist turns them back the other way.
    let back = m.state(&pressed.with_torque(-0.004));
    let d1 = back.magnet_displacement[1] - a.magnet_displacement[1];
    let d1p = b.magnet_displacement[1] - a.magnet_displacement[1];
    assert!(
        (d1.y + d1p.y).abs() < 1e-3 * d1p.y.abs(),
        "{d1:?} vs {d1p:?}"
    );
}

#[test]
fn the_reading_clips_at_the_measurement_range() {
    let m = EFlesh::new(EFleshParams::builtin());
    let p = m.params().clone();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    // Fields beyond the range on two channels: the chip reports the range, whatever the
    // noise, and the host subtracts its rest baseline from that.
    let mut state = m.state(&ball(0.004, [0.0, 0.0], 0.0));
    state.field[2] = 0.1; // 100 mT on chip 0's z
    state.field[3] = -0.05; // -50 mT on chip 1's x
    let o = m.reading(&state, &mut rng);
    let base = m.rest_field_ut();
    assert_eq!(o.field_ut[2], (p.range_z_ut - base[2]) as f32);
    assert_eq!(o.field_ut[3], (-p.range_xy_ut - base[3]) as f32);
    // A chip set to a range just above its rest field: pressing harder saturates its z
    // reading at the range, while a light press reads as it does with the shipped range.
    let rest_z = m.rest_field_ut()[2];
    let mut narrow = p.clone();
    narrow.range_z_ut = rest_z.abs() + 1_000.0;
    let clipped = EFlesh::new(narrow);
    let top = (clipped.params().range_z_ut * rest_z.signum() - rest_z) as f32;
    let mut readings = Vec::new();
    for f in [0.2, 2.0, 6.0, 12.0] {
        let c = ball(0.004, [0.0, 0.0], f);
        let mut r1 = ChaCha8Rng::seed_from_u64(9);
        let mut r2 = ChaCha8Rng::seed_from_u64(9);
        let wide = m.reading(&m.state(&c), &mut r1).field_ut[2];
        let z = clipped.reading(&clipped.state(&c), &mut r2).field_ut[2];
        println!("{f} N: shipped range {wide} uT, narrow range {z} uT (top {top})");
        assert!(z.abs() <= top.abs(), "{f} N: {z} beyond {top}");
        if wide.abs() < top.abs() {
            assert_eq!(z, wide, "{f} N: within the range the two agree");
        } else {
            assert_eq!(z, top, "{f} N: beyond the range the reading is the range");
        }
        readings.push(wide);
    }
    assert!(
        readings.iter().any(|w| w.abs() > top.abs()),
        "no press reached the range: {readings:?}"
    );
}
