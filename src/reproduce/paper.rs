//! The paper's reference numbers (Section 4) and its orderings, checked against ours.

use serde::{Deserialize, Serialize};

use crate::train::loss::Objective;

use super::report::VariantReport;
use super::stats::*;

/// The numbers the paper states (Section 4; the rest are only in its figures).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PaperValues {
    /// Sensor probe accuracy.
    pub sensor_probe: Option<f64>,
    /// Transitive D-F cosine.
    pub transitive: Option<f64>,
    /// Object classification, self.
    pub object_self: Option<f64>,
    /// Object classification, cross.
    pub object_cross: Option<f64>,
}

/// What the paper's text reports for an objective variant.
pub fn paper_values(o: Objective) -> PaperValues {
    let none = PaperValues {
        sensor_probe: None,
        transitive: None,
        object_self: None,
        object_cross: None,
    };
    match o {
        Objective::Tactx => PaperValues {
            sensor_probe: Some(0.475),
            transitive: Some(0.928),
            object_self: Some(0.608),
            object_cross: Some(0.562),
        },
        Objective::ReconOnly => PaperValues {
            sensor_probe: Some(0.675),
            transitive: Some(0.626),
            ..none
        },
        Objective::L2Align => PaperValues {
            transitive: Some(0.679),
            ..none
        },
        Objective::ContrastiveOnly => none,
    }
}

/// Whether one of the paper's orderings holds on our data.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Check {
    /// The paper's claim.
    pub claim: String,
    /// The paper's numbers behind it.
    pub paper: String,
    /// Holds, does not hold, or cannot be judged (a variant or number is missing).
    pub holds: Option<bool>,
    /// Our numbers.
    pub ours: String,
}

/// The paper's orderings on the seed means.
pub fn checks(variants: &[VariantReport]) -> Vec<Check> {
    let get = |o: Objective, f: &dyn Fn(&Summary) -> Stat| -> Option<f64> {
        variants
            .iter()
            .find(|v| v.objective == o)
            .and_then(|v| f(&v.summary).mean)
    };
    use Objective::*;
    let mut out = Vec::new();

    let probe = |o| get(o, &|s| s.sensor_probe);
    let (t, r, l) = (probe(Tactx), probe(ReconOnly), probe(L2Align));
    let dist = |x: f64| (x - 1.0 / 3.0).abs();
    out.push(Check {
        claim: "sensor probe: TactX closest to chance (33.3%) among the reconstruction-based \
                variants (TactX, reconstruction-only, L2-alignment)"
            .into(),
        paper: "reconstruction-only 67.5% -> TactX 47.5%".into(),
        holds: match (t, r, l) {
            (Some(t), Some(r), Some(l)) => Some(dist(t) < dist(r) && dist(t) < dist(l)),
            _ => None,
        },
        ours: format!(
            "TactX {}, reconstruction-only {}, L2-alignment {}",
            pct(t),
            pct(r),
            pct(l)
        ),
    });

    let tr = |o| get(o, &|s| s.transitive);
    let (t, l, r) = (tr(Tactx), tr(L2Align), tr(ReconOnly));
    out.push(Check {
        claim: "transitive D-F cosine: TactX > L2-alignment > reconstruction-only".into(),
        paper: "0.928 > 0.679 > 0.626".into(),
        holds: match (t, l, r) {
            (Some(t), Some(l), Some(r)) => Some(t > l && l > r),
            _ => None,
        },
        ours: format!(
            "TactX {}, L2-alignment {}, reconstruction-only {}",
            fmt(t),
            fmt(l),
            fmt(r)
        ),
    });

    for (name, f, paper) in [
        (
            "self",
            (&|s: &Summary| s.object_self) as &dyn Fn(&Summary) -> Stat,
            "60.8%",
        ),
        ("cross", &|s: &Summary| s.object_cross, "56.2%"),
    ] {
        let vals: Vec<(Objective, Option<f64>)> = variants
            .iter()
            .map(|v| (v.objective, f(&v.summary).mean))
            .collect();
        let t = get(Tactx, f);
        let holds = if vals.len() == 4 && vals.iter().all(|(_, v)| v.is_some()) {
            t.map(|t| {
                vals.iter()
                    .filter(|(o, _)| *o != Tactx)
                    .all(|(_, v)| t > v.expect("checked"))
            })
        } else {
            None
        };
        out.push(Check {
            claim: format!("object classification ({name}): TactX highest of the four variants"),
            paper: format!("TactX {paper}, the highest"),
            holds,
            ours: vals
                .iter()
                .map(|(o, v)| format!("{} {}", o.name(), pct(*v)))
                .collect::<Vec<_>>()
                .join(", "),
        });
    }

    let pc = |o| get(o, &|s| s.pair_cosine_mean);
    let obj = |o| {
        let s = get(o, &|s| s.object_self)?;
        let c = get(o, &|s| s.object_cross)?;
        Some((s + c) / 2.0)
    };
    let (c_pc, r_pc, c_obj, t_obj) = (
        pc(ContrastiveOnly),
        pc(ReconOnly),
        obj(ContrastiveOnly),
        obj(Tactx),
    );
    out.push(Check {
        claim: "contrastive-only: high positive-pair similarity (above reconstruction-only) but \
                weaker content (object accuracy, self and cross averaged, below TactX)"
            .into(),
        paper: "stated qualitatively (Section 4.1)".into(),
        holds: match (c_pc, r_pc, c_obj, t_obj) {
            (Some(a), Some(b), Some(c), Some(d)) => Some(a > b && c < d),
            _ => None,
        },
        ours: format!(
            "pair cosine: contrastive-only {}, reconstruction-only {}; object accuracy: \
             contrastive-only {}, TactX {}",
            fmt(c_pc),
            fmt(r_pc),
            pct(c_obj),
            pct(t_obj)
        ),
    });
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stat(v: f64) -> Stat {
        Stat {
            mean: Some(v),
            std: Some(0.0),
            n: 1,
        }
    }

    /// A variant whose summary has these seed means (fraction or cosine).
    fn variant(
        o: Objective,
        probe: f64,
        transitive: f64,
        obj: (f64, f64),
        pc: f64,
    ) -> VariantReport {
        let summary = Summary {
            sensor_probe: stat(probe),
            transitive: stat(transitive),
            object_self: stat(obj.0),
            object_cross: stat(obj.1),
            pair_cosine_mean: stat(pc),
            ..Summary::default()
        };
        VariantReport {
            objective: o,
            seeds: Vec::new(),
            summary,
            paper: paper_values(o),
            runs: Vec::new(),
        }
    }

    fn verdicts(v: &[VariantReport]) -> Vec<Option<bool>> {
        checks(v).iter().map(|c| c.holds).collect()
    }

    use Objective::*;

    /// The paper's own numbers: every ordering holds.
    fn as_the_paper() -> Vec<VariantReport> {
        vec![
            variant(Tactx, 0.475, 0.928, (0.608, 0.562), 0.80),
            variant(ReconOnly, 0.675, 0.626, (0.50, 0.40), 0.30),
            variant(ContrastiveOnly, 0.90, 0.70, (0.30, 0.25), 0.90),
            variant(L2Align, 0.60, 0.679, (0.45, 0.35), 0.50),
        ]
    }

    #[test]
    fn the_papers_numbers_satisfy_every_ordering() {
        assert_eq!(verdicts(&as_the_paper()), vec![Some(true); 5]);
    }

    #[test]
    fn each_ordering_fails_when_its_numbers_are_inverted() {
        // Sensor probe: TactX farther from chance than reconstruction-only.
        let mut v = as_the_paper();
        v[0].summary.sensor_probe = stat(0.95);
        assert_eq!(verdicts(&v)[0], Some(false));
        // Closeness to chance is distance from 1/3: reconstruction-only at 0.40 beats 0.475.
        let mut v = as_the_paper();
        v[1].summary.sensor_probe = stat(0.40);
        assert_eq!(verdicts(&v)[0], Some(false));
        // Transitive: L2 above TactX, then reconstruction-only above L2.
        let mut v = as_the_paper();
        v[3].summary.transitive = stat(0.95);
        assert_eq!(verdicts(&v)[1], Some(false));
        let mut v = as_the_paper();
        v[1].summary.transitive = stat(0.70);
        assert_eq!(verdicts(&v)[1], Some(false));
        // Objects self and cross: another variant above TactX.
        let mut v = as_the_paper();
        v[2].summary.object_self = stat(0.70);
        assert_eq!(verdicts(&v)[2..4], [Some(false), Some(true)]);
        let mut v = as_the_paper();
        v[3].summary.object_cross = stat(0.60);
        assert_eq!(verdicts(&v)[2..4], [Some(true), Some(false)]);
        // Contrastive-only: pair cosine below reconstruction-only, or content above TactX.
        let mut v = as_the_paper();
        v[2].summary.pair_cosine_mean = stat(0.20);
        assert_eq!(verdicts(&v)[4], Some(false));
        let mut v = as_the_paper();
        v[2].summary.object_self = stat(0.65);
        v[2].summary.object_cross = stat(0.60);
        assert_eq!(verdicts(&v)[4], Some(false));
    }

    #[test]
    fn a_missing_variant_or_number_is_not_judged() {
        let v: Vec<VariantReport> = as_the_paper().into_iter().take(3).collect();
        let got = verdicts(&v);
        assert_eq!(
            got[0], None,
            "no L2-alignment: the probe ordering cannot be judged"
        );
        assert_eq!(got[1], None);
        assert_eq!(got[2], None);
        let mut v = as_the_paper();
        v[0].summary.transitive = Stat::default();
        assert_eq!(verdicts(&v)[1], None);
    }
}
