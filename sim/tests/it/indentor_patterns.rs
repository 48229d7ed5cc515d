//! Each of the ten indentors leaves its own pattern on the Daimon gel and the FlexiTac grid
//! (point, edge and area contacts differ), so paired data can carry object identity; and
//! each one pressed on the shipped FlexiTac passes the paper's contact gate. The sourced
//! board (`FlexiTacParams::sourced_board`) is checked for what its circuit predicts.

use nalgebra::UnitQuaternion;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use sensor_models::{
    Contact, Daimon, DaimonParams, FlexiTac, FlexiTacParams, Observation, SensorModel, SensorParams,
};
use sim::{ContactClass, IndentorCatalogue};

/// Normal force of every press (N): mid-range of the grasp protocol.
const FORCE: f64 = 6.0;

fn catalogue() -> IndentorCatalogue {
    IndentorCatalogue::load(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../assets/indentors.toml"),
    )
    .unwrap()
}

/// Pattern normalized to unit length, so that only its shape counts, not its strength.
fn unit(v: Vec<f64>) -> Vec<f64> {
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    assert!(n > 0.0, "an indentor pressed left no pattern");
    v.into_iter().map(|x| x / n).collect()
}

fn distance(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt()
}

fn patterns(
    model: &dyn SensorModel,
    pick: impl Fn(&Observation) -> Vec<f64>,
) -> Vec<(String, ContactClass, Vec<f64>)> {
    let cat = catalogue();
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    cat.iter()
        .map(|ind| {
            let rot = UnitQuaternion::identity() * ind.orientation();
            let c = Contact::pressed(ind.shape.clone(), rot, [0.0, 0.0], FORCE);
            (
                ind.name.clone(),
                ind.contact_class,
                unit(pick(&model.observe(&c, &mut rng))),
            )
        })
        .collect()
}

fn assert_all_distinct(name: &str, p: &[(String, ContactClass, Vec<f64>)], min: f64) {
    assert_eq!(p.len(), 10);
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let d = distance(&p[i].2, &p[j].2);
            assert!(
                d > min,
                "{name}: {} and {} look alike (distance {d:.3})",
                p[i].0,
                p[j].0
            );
        }
    }
}

#[test]
fn daimon_depth_patterns_differ_between_all_ten_indentors() {
    let m = Daimon::new(DaimonParams::builtin());
    let p = patterns(&m, |o| match o {
        // The imprint's core: depth above half its peak, so the far-field sink-in that every
        // contact shares does not mask the shape.
        Observation::Daimon(d) => {
            let depth = d.channel(0);
            let peak = depth.iter().cloned().fold(0.0f32, f32::max);
            depth
                .iter()
                .map(|&v| if v > 0.5 * peak { v as f64 } else { 0.0 })
                .collect()
        }
        _ => unreachable!(),
    });
    assert_all_distinct("daimon", &p, 0.2);
    // The point contact leaves the smallest imprint.
    let size = |v: &[f64]| v.iter().filter(|&&x| x > 0.0).count();
    let ball = p.iter().find(|x| x.1 == ContactClass::Point).unwrap();
    for other in p.iter().filter(|x| x.1 != ContactClass::Point) {
        assert!(
            size(&ball.2) < size(&other.2),
            "{} imprint not larger than the point contact's",
            other.0
        );
    }
}

/// One indentor pressed on the FlexiTac pad: its name, the load map (N per taxel), the
/// board's signal (noise-free ADC code above each taxel's rest code) and the host's grid.
type FlexiTacMap = (String, Vec<f64>, Vec<f64>, Vec<f64>);

/// Every indentor pressed at pad point `center` (m).
fn flexitac_maps_at(m: &FlexiTac, center: [f64; 2]) -> Vec<FlexiTacMap> {
    let rest = m
        .state(&Contact::pressed(
            sensor_models::Shape::Sphere { radius: 0.004 },
            UnitQuaternion::identity(),
            [0.0, 0.0],
            0.0,
        ))
        .code;
    let mut rng = ChaCha8Rng::seed_from_u64(0);
    catalogue()
        .iter()
        .map(|ind| {
            let rot = UnitQuaternion::identity() * ind.orientation();
            let c = Contact::pressed(ind.shape.clone(), rot, center, FORCE);
            let s = m.state(&c);
            let signal = s.code.iter().zip(&rest).map(|(a, b)| a - b).collect();
            let grid = match m.observe(&c, &mut rng) {
                Observation::FlexiTac(f) => f.pressure.iter().map(|&v| v as f64).collect(),
                _ => unreachable!(),
            };
            (ind.name.clone(), s.taxel_force, signal, grid)
        })
        .collect()
}

/// Every indentor pressed at the pad centre (the corner of four taxels).
fn flexitac_maps(m: &FlexiTac) -> Vec<FlexiTacMap> {
    flexitac_maps_at(m, [0.0, 0.0])
}

#[test]
fn flexitac_grid_patterns_differ_between_all_ten_indentors() {
    // The shipped default (penalty bed, floating idle lines): the host's grid itself.
    let m = FlexiTac::new(FlexiTacParams::builtin());
    let p = patterns(&m, |o| match o {
        Observation::FlexiTac(f) => f.pressure.iter().map(|&v| v as f64).collect(),
        _ => unreachable!(),
    });
    assert_all_distinct("flexitac", &p, 0.1);
}

#[test]
fn every_indentor_passes_the_papers_flexitac_gate_on_the_default() {
    // The paper's FlexiTac contact gate (dataset::pairing::FLEXITAC_GATE): grid mean above
    // 0.01. The real FlexiTac passed it for all ten objects; the shipped default must too,
    // at 6 N on a fresh film, both at the pad centre (a corner of four taxels) and on the
    // centre of one taxel, where a small contact loads the fewest taxels. (The dataset
    // crate is not a dependency of sim.)
    const FLEXITAC_GATE: f64 = 0.01;
    let m = FlexiTac::new(FlexiTacParams::builtin());
    let mut failed = Vec::new();
    for center in [[0.0, 0.0], [0.001, 0.001]] {
        for (name, _, _, grid) in flexitac_maps_at(&m, center) {
            let lit = grid.iter().filter(|&&v| v > 0.0).count();
            let mean = grid.iter().sum::<f64>() / grid.len() as f64;
            eprintln!("{name:>17} at {center:?}: {lit:3} taxels lit, grid mean {mean:.4}");
            if mean <= FLEXITAC_GATE {
                failed.push(format!("{name} at {center:?} ({lit} lit, mean {mean:.4})"));
            }
        }
    }
    assert!(failed.is_empty(), "under the gate: {}", failed.join(", "));
}

#[test]
fn flexitac_board_patterns_differ_wherever_the_loads_differ() {
    // The sourced board's own signal (what the host calls raw - baseline, before its dead
    // band). On the bare laminate (its stiffness from its layers, docs/physics.md) the
    // 4 mm ball, the 15 mm ball and the ellipse all press within the four taxels around the
    // pad centre at 6 N: their load maps coincide and no readout can tell them apart. Every
    // pair whose loads differ must stay apart in the board's signal.
    let m = FlexiTac::new(FlexiTacParams::sourced_board());
    let maps = flexitac_maps(&m);
    for i in 0..maps.len() {
        for j in i + 1..maps.len() {
            let (a, b) = (&maps[i], &maps[j]);
            let load = distance(&unit(a.1.clone()), &unit(b.1.clone()));
            let signal = distance(&unit(a.2.clone()), &unit(b.2.clone()));
            eprintln!(
                "{:>17} / {:<17} load {load:.3}, signal {signal:.3}",
                a.0, b.0
            );
            if load > 0.1 {
                assert!(
                    signal > 0.1,
                    "flexitac: {} and {} load differently ({load:.3}) but read alike ({signal:.3})",
                    a.0,
                    b.0
                );
            }
        }
    }
}

#[test]
fn flexitac_host_grid_lights_at_most_a_few_taxels_of_a_sense_line() {
    // The sourced board holds every idle drive line LOW and reads the sense line through a
    // pull-down R1, so a row's codes share one divider: sum over c of code(r, c) < full
    // scale. The
    // host lights a taxel only above rest + its dead band, so at most
    // full / (dead band + rest) taxels of one sense line can ever light, whatever the
    // force, film or stiffness. Contacts lying along a sense line with more pressed taxels
    // than that (the horizontal cylinder, the triangle's apex edge, the horizontal plane)
    // leave the host's grid dark; see docs/physics.md, FlexiTac.
    let m = FlexiTac::new(FlexiTacParams::sourced_board());
    let p = m.params();
    let (nr, nc) = (p.rows, p.cols);
    let full = ((1u32 << p.adc_bits) - 1) as f64;
    let dead = p.deadband * (1u32 << p.wire_shift) as f64;
    let limit = (full / dead).floor() as usize;
    for (name, force, signal, grid) in flexitac_maps(&m) {
        for r in 0..nr {
            let row = r * nc..(r + 1) * nc;
            let lit = grid[row.clone()].iter().filter(|&&v| v > 0.0).count();
            let pressed = force[row.clone()].iter().filter(|&&f| f > 1e-3).count();
            let sum: f64 = signal[row].iter().filter(|&&v| v > 0.0).sum();
            assert!(sum < full, "{name}, row {r}: signal sum {sum}");
            assert!(
                lit <= limit,
                "{name}, row {r}: {lit} lit of {pressed} pressed"
            );
        }
        let lit = grid.iter().filter(|&&v| v > 0.0).count();
        let widest = (0..nr)
            .map(|r| (0..nc).filter(|&c| force[r * nc + c] > 1e-3).count())
            .max()
            .unwrap();
        let mean = grid.iter().sum::<f64>() / grid.len() as f64;
        eprintln!(
            "{name:>17}: {lit:3} taxels lit, grid mean {mean:.4}, at most {widest:2} pressed \
             in one row"
        );
        if widest <= limit / 2 {
            assert!(
                lit > 0,
                "{name}: nothing lit though no row has over {widest} pressed"
            );
        }
    }
}
