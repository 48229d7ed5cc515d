//! The policy study's tables laid out like the paper's (in-domain, same-sensor averages,
//! cross-sensor transfer, the headline) with the paper's numbers beside ours, and the
//! transfer figures.

use std::fmt::Write;
use std::path::Path;

use anyhow::Result;
use sensor_models::SensorKind;

use super::Variant;
use super::paper::{self, CROSS, DIRECTIONS, HEADLINE, IN_DOMAIN, SETTINGS};
use super::study::PolicyStudyReport;

/// Successes of 10 over the runs of one cell: (mean, sample std, runs).
pub fn cell(
    r: &PolicyStudyReport,
    setting: &str,
    v: Variant,
    source: SensorKind,
    deploy: SensorKind,
) -> Option<(f64, f64, usize)> {
    let (source, deploy) = if v == Variant::Vision {
        // One vision-only policy per run stands for every direction (see `study`).
        let s = r.study.sensors[0];
        (s, s)
    } else {
        (source, deploy)
    };
    let xs: Vec<f64> = r
        .scores
        .iter()
        .filter(|s| s.setting == setting && s.variant == v)
        .filter(|s| s.source == source && s.deploy == deploy && s.rollouts > 0)
        .map(|s| 10.0 * s.successes as f64 / s.rollouts as f64)
        .collect();
    if xs.is_empty() {
        return None;
    }
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    let sd = if xs.len() > 1 {
        (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    Some((m, sd, xs.len()))
}

fn sensor_name(k: SensorKind) -> &'static str {
    match k {
        SensorKind::Daimon => "Daimon",
        SensorKind::EFlesh => "eFlesh",
        SensorKind::FlexiTac => "FlexiTac",
    }
}

fn sensor_index(k: SensorKind) -> usize {
    SensorKind::ALL
        .iter()
        .position(|&s| s == k)
        .expect("a sensor")
}

fn settings(r: &PolicyStudyReport) -> Vec<&str> {
    SETTINGS
        .iter()
        .copied()
        .filter(|s| r.study.tasks.iter().any(|t| t == s))
        .collect()
}

/// The mean success rate (%) of `v` over every study direction and setting, ours.
pub fn headline(r: &PolicyStudyReport, v: Variant) -> Option<f64> {
    let mut xs = Vec::new();
    for s in settings(r) {
        for &(a, b) in &DIRECTIONS {
            if r.study.sensors.contains(&a) && r.study.sensors.contains(&b) {
                xs.extend(cell(r, s, v, a, b).map(|c| 10.0 * c.0));
            }
        }
    }
    (!xs.is_empty()).then(|| xs.iter().sum::<f64>() / xs.len() as f64)
}

/// The markdown report of the study.
pub fn markdown(r: &PolicyStudyReport) -> String {
    let cols = settings(r);
    let header = |first: &str| {
        let mut h = format!("| {first} |");
        for c in &cols {
            h.push_str(&format!(" {c} |"));
        }
        h.push('\n');
        h.push_str(&"|---".repeat(cols.len() + 1));
        h.push_str("|\n");
        h
    };
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# Policy study (Section 4.4)\n\n{} training run(s) of {} steps per policy, {} rollouts \
         per deployment; successes of 10 (rescaled when fewer rollouts ran), ours first and \
         the paper's in parentheses. The demonstrations of every source sensor are the same \
         simulated episodes, so one vision-only policy per run stands for every sensor and \
         direction.\n",
        r.study.runs, r.steps, r.study.rollouts
    );
    let fmt = |c: Option<(f64, f64, usize)>| match c {
        Some((m, s, n)) if n > 1 => format!("{m:.1} ± {s:.1}"),
        Some((m, _, _)) => format!("{m:.1}"),
        None => "-".into(),
    };
    // In-domain.
    md.push_str("## In-domain (same sensor for training and deployment)\n\n");
    md.push_str(&header("method / sensor"));
    for (mi, (v, name)) in [
        (Variant::Vision, "Vision only"),
        (Variant::Raw, "Vision + raw tactile"),
        (Variant::Tactx, "Vision + TactX"),
    ]
    .into_iter()
    .enumerate()
    {
        for &k in &r.study.sensors {
            let _ = write!(md, "| {name} / {} |", sensor_name(k));
            for c in &cols {
                let p = paper::setting(c).map(|j| IN_DOMAIN[mi][sensor_index(k)][j]);
                let ours = fmt(cell(r, c, v, k, k));
                let _ = write!(
                    md,
                    " {ours} ({}) |",
                    p.map_or("-".into(), |p| p.to_string())
                );
            }
            md.push('\n');
        }
    }
    // Same-sensor averages.
    md.push_str("\n## Same-sensor averages\n\n| setting | Vision | + raw tactile | + TactX |\n");
    md.push_str("|---|---|---|---|\n");
    for c in &cols {
        let _ = write!(md, "| {c} |");
        for (mi, v) in [Variant::Vision, Variant::Raw, Variant::Tactx]
            .into_iter()
            .enumerate()
        {
            let ours: Vec<f64> = r
                .study
                .sensors
                .iter()
                .filter_map(|&k| cell(r, c, v, k, k).map(|x| x.0))
                .collect();
            let j = paper::setting(c).expect("a paper setting");
            let p = IN_DOMAIN[mi].iter().map(|s| s[j] as f64).sum::<f64>() / 3.0;
            let o = if ours.is_empty() {
                "-".to_string()
            } else {
                format!("{:.2}", ours.iter().sum::<f64>() / ours.len() as f64)
            };
            let _ = write!(md, " {o} ({p:.2}) |");
        }
        md.push('\n');
    }
    // Cross-sensor.
    md.push_str("\n## Cross-sensor transfer (zero-shot)\n\n");
    md.push_str(&header("method / source -> deploy"));
    for (mi, (v, name)) in [
        (Variant::Vision, "Vision"),
        (Variant::Contact, "Binary contact"),
        (Variant::Tactx, "TactX"),
    ]
    .into_iter()
    .enumerate()
    {
        for (di, &(a, b)) in DIRECTIONS.iter().enumerate() {
            if !(r.study.sensors.contains(&a) && r.study.sensors.contains(&b)) {
                continue;
            }
            let _ = write!(md, "| {name} / {} -> {} |", sensor_name(a), sensor_name(b));
            for c in &cols {
                let (pm, ps) = CROSS[mi][di][paper::setting(c).expect("a paper setting")];
                let _ = write!(md, " {} ({pm:.1} ± {ps:.1}) |", fmt(cell(r, c, v, a, b)));
            }
            md.push('\n');
        }
    }
    // Headline.
    let paper_contact = {
        let all: Vec<f64> = CROSS[1].iter().flatten().map(|&(m, _)| m).collect();
        10.0 * all.iter().sum::<f64>() / all.len() as f64
    };
    md.push_str("\n## Headline: mean transfer success over directions and settings\n\n");
    md.push_str("| method | ours | paper |\n|---|---|---|\n");
    for (v, p) in [
        (Variant::Vision, HEADLINE.0),
        (Variant::Contact, paper_contact),
        (Variant::Tactx, HEADLINE.1),
    ] {
        let o = headline(r, v).map_or("-".into(), |x| format!("{x:.1} %"));
        let _ = writeln!(md, "| {v} | {o} | {p:.1} % |");
    }
    let (vo, to) = (headline(r, Variant::Vision), headline(r, Variant::Tactx));
    let verdict = match (vo, to) {
        (Some(v), Some(t)) if t > v => "holds at this scale: TactX transfer beats vision-only",
        // No policy of either kind succeeded anywhere: the comparison says nothing yet.
        (Some(_), Some(_)) if r.scores.iter().all(|s| s.successes == 0) => {
            "cannot be judged at this scale: no policy succeeded, in-domain or across sensors"
        }
        (Some(_), Some(_)) => {
            "does not hold at this scale: TactX transfer does not beat vision-only"
        }
        _ => "cannot be judged: a method was not run",
    };
    let _ = writeln!(
        md,
        "\nThe paper's claim (TactX transfer above vision-only) {verdict}."
    );
    if !r.recordings.is_empty() {
        md.push_str(
            "\n## Recorded rollouts\n\nRollout 0 of each setting (the scene, both cameras, the \
             pads' forces, the tactile signals and the actions), for `rerun FILE`:\n\n\
             | file | setting | policy | trained on -> deployed with | outcome |\n\
             |---|---|---|---|---|\n",
        );
        for c in &r.recordings {
            let outcome = if c.success { "succeeded" } else { "failed" };
            let _ = writeln!(
                md,
                "| `recordings/{}` | {} | {} | {} -> {} | {outcome} after {} steps |",
                c.file,
                c.setting,
                c.variant,
                sensor_name(c.source),
                sensor_name(c.deploy),
                c.steps
            );
        }
    }
    md
}

/// `figures/transfer-<setting>.png`: success rate per direction, one bar per method.
pub fn figures(r: &PolicyStudyReport, dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir)?;
    let dirs: Vec<(SensorKind, SensorKind)> = DIRECTIONS
        .iter()
        .copied()
        .filter(|(a, b)| r.study.sensors.contains(a) && r.study.sensors.contains(b))
        .collect();
    if dirs.is_empty() {
        return Ok(());
    }
    let groups: Vec<String> = dirs
        .iter()
        .map(|(a, b)| format!("{} -> {}", sensor_name(*a), sensor_name(*b)))
        .collect();
    let methods = [Variant::Vision, Variant::Contact, Variant::Tactx];
    let names: Vec<String> = methods.iter().map(|v| v.name().to_string()).collect();
    for s in settings(r) {
        let values: Vec<Vec<(f64, Option<f64>)>> = dirs
            .iter()
            .map(|&(a, b)| {
                methods
                    .iter()
                    .map(|&v| match cell(r, s, v, a, b) {
                        Some((m, sd, _)) => (m / 10.0, Some(sd / 10.0)),
                        None => (f64::NAN, None),
                    })
                    .collect()
            })
            .collect();
        let title = format!("Zero-shot transfer: {s}");
        crate::eval::plots::grouped_bars(
            &dir.join(format!("transfer-{s}.png")),
            &crate::eval::plots::Bars {
                title: &title,
                y_label: "success",
                groups: &groups,
                variants: &names,
                values: &values,
                y_range: (0.0, 1.0),
                percent: true,
                reference: None,
            },
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::policy::PolicyStudy;
    use crate::imitation::study::Score;

    /// A study of pick-and-place between eFlesh and FlexiTac where vision-only and TactX
    /// succeed `vision` and `tactx` times in each of their deployments.
    fn report(vision: usize, tactx: usize) -> PolicyStudyReport {
        use SensorKind::{EFlesh, FlexiTac};
        let mut scores = Vec::new();
        for (variant, successes) in [(Variant::Vision, vision), (Variant::Tactx, tactx)] {
            for (source, deploy) in [(EFlesh, FlexiTac), (FlexiTac, EFlesh), (EFlesh, EFlesh)] {
                scores.push(Score {
                    setting: "pick_and_place".into(),
                    variant,
                    source,
                    deploy,
                    run: 0,
                    successes,
                    rollouts: 5,
                });
            }
        }
        PolicyStudyReport {
            study: PolicyStudy {
                tasks: vec!["pick_and_place".into()],
                sensors: vec![EFlesh, FlexiTac],
                variants: vec!["vision".into(), "tactx".into()],
                runs: 1,
                rollouts: 5,
            },
            steps: 10,
            scores,
            recordings: Vec::new(),
        }
    }

    #[test]
    fn the_verdict_says_when_no_policy_succeeded_at_all() {
        let verdict = |r: &PolicyStudyReport| {
            let md = markdown(r);
            md.lines()
                .find(|l| l.starts_with("The paper's claim"))
                .unwrap()
                .to_string()
        };
        assert!(
            verdict(&report(0, 0)).contains("cannot be judged at this scale: no policy succeeded")
        );
        assert!(verdict(&report(1, 3)).contains("holds at this scale"));
        assert!(verdict(&report(3, 1)).contains("does not hold at this scale"));
        assert!(verdict(&report(2, 2)).contains("does not hold at this scale"));
    }
}
