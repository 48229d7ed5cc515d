//! `report.json` and `report.md`: the study's results laid out like the paper's tables.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};

use crate::train::loss::Objective;

use super::StageTime;
use super::paper::*;
use super::stats::*;

/// `format` of `report.json`.
pub const REPORT_FORMAT: &str = "tactx-report/1";

/// One objective variant's results.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VariantReport {
    /// The variant.
    pub objective: Objective,
    /// Its numbers at each seed.
    pub seeds: Vec<Headline>,
    /// Over seeds.
    pub summary: Summary,
    /// What the paper reports.
    pub paper: PaperValues,
    /// Its run folders.
    pub runs: Vec<PathBuf>,
}

/// `report.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// [`REPORT_FORMAT`].
    pub format: String,
    /// The preset.
    pub preset: PathBuf,
    /// SHA-256 of its text.
    pub preset_sha256: String,
    /// SHA-256 of the preset the dataset was generated from.
    pub dataset_config_sha256: String,
    /// Training seeds.
    pub seeds: Vec<u64>,
    /// The untrained encoders (each seed's initialization), as a baseline.
    pub untrained: Summary,
    /// Untrained numbers per seed.
    pub untrained_seeds: Vec<Headline>,
    /// Each objective variant.
    pub variants: Vec<VariantReport>,
    /// The paper's orderings, checked.
    pub checks: Vec<Check>,
    /// Stage wall times: this invocation's, and each stage's last run.
    pub stages: Vec<StageTime>,
    /// The scaling curves, when the preset asks for them.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub scaling: Option<super::scaling::Scaling>,
    /// The policy study (Section 4.4), when the preset has `[policy.study]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub policy: Option<crate::imitation::study::PolicyStudyReport>,
}

/// Does the latent carry the contact: per-sensor KL, active units and self-reconstruction of
/// the posterior mean against the training-mean predictor, validation.
pub(super) fn latent_section(s: &mut String, r: &Report) {
    use std::fmt::Write as _;
    if r.variants
        .iter()
        .all(|v| v.summary.latent_kl.iter().all(|k| k.n == 0))
    {
        return;
    }
    let _ = writeln!(
        s,
        "\n## Does the latent carry the contact? (validation, per sensor D / E / F)\n\n\
         | variant | KL (nats, summed over the latent) | active units | self-recon of g(mu) | \
         training-mean predictor | training-median predictor |\n|---|---|---|---|---|---|"
    );
    let three = |st: &[Stat; 3]| {
        st.iter()
            .map(|x| cell(x, false))
            .collect::<Vec<_>>()
            .join(" / ")
    };
    let units = |st: &[Stat; 3]| {
        st.iter()
            .map(|x| x.mean.map_or("—".to_string(), |m| format!("{m:.1}")))
            .collect::<Vec<_>>()
            .join(" / ")
    };
    for v in &r.variants {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} |",
            v.objective.name(),
            three(&v.summary.latent_kl),
            units(&v.summary.active_units),
            three(&v.summary.latent_recon_self),
            three(&v.summary.latent_recon_mean),
            three(&v.summary.latent_recon_median)
        );
    }
    let _ = writeln!(
        s,
        "\nA KL of a few tenths of a nat, no active unit (Burda et al.'s criterion: the \
         posterior mean's variance over the data above 0.01) and a reconstruction no better \
         than a per-element constant mean the posterior has collapsed: the decoders see prior \
         noise and output a constant. Under the L1 loss the best constant is the per-element \
         median, well below the mean for sparse signals (FlexiTac)."
    );
}

pub(super) fn cell(s: &Stat, percent: bool) -> String {
    let k = if percent { 100.0 } else { 1.0 };
    match (s.mean, s.std) {
        (Some(m), Some(sd)) if s.n > 1 => {
            if percent {
                format!("{:.1} ± {:.1}%", m * k, sd * k)
            } else {
                format!("{m:.3} ± {sd:.3}")
            }
        }
        (Some(m), _) => {
            if percent {
                format!("{:.1}%", m * k)
            } else {
                format!("{m:.3}")
            }
        }
        _ => "n/a".into(),
    }
}

pub(super) fn paper_cell(v: Option<f64>, percent: bool) -> String {
    match v {
        Some(x) if percent => format!("{:.1}%", x * 100.0),
        Some(x) => format!("{x:.3}"),
        None => "—".into(),
    }
}

/// `report.md`: the paper's comparisons as tables, our value beside the paper's.
pub fn markdown(r: &Report) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let seeds = r
        .seeds
        .iter()
        .map(u64::to_string)
        .collect::<Vec<_>>()
        .join(", ");
    let _ = writeln!(s, "# TactX representation study (Sections 4.1 to 4.3)\n");
    let _ = writeln!(
        s,
        "Preset `{}` (SHA-256 `{}`), seeds {seeds}. Every number is computed on frozen \
         posterior means of contact-gated validation frames (unseen trajectories); classifiers \
         are fitted on the training split. With several seeds: mean ± standard deviation. \
         \"—\": the paper gives the number only in a figure.\n",
        r.preset.display(),
        &r.preset_sha256[..r.preset_sha256.len().min(12)]
    );
    let _ = writeln!(s, "## Orderings the paper reports\n");
    for c in &r.checks {
        let mark = match c.holds {
            Some(true) => "holds",
            Some(false) => "does NOT hold",
            None => "not judged (missing variant or number)",
        };
        let _ = writeln!(
            s,
            "- **{}** — {mark}. Paper: {}. Ours: {}.",
            c.claim, c.paper, c.ours
        );
    }
    let _ = writeln!(s, "\n## 4.1 Positive-pair alignment (mean cosine)\n");
    let _ = writeln!(
        s,
        "| variant | D-E | E-F | F-D | mean |\n|---|---|---|---|---|"
    );
    let row = |name: &str, sm: &Summary| {
        format!(
            "| {name} | {} | {} | {} | {} |",
            cell(&sm.pair_cosine.de, false),
            cell(&sm.pair_cosine.ef, false),
            cell(&sm.pair_cosine.fd, false),
            cell(&sm.pair_cosine_mean, false)
        )
    };
    let _ = writeln!(s, "{}", row("untrained", &r.untrained));
    for v in &r.variants {
        let _ = writeln!(s, "{}", row(v.objective.name(), &v.summary));
    }
    let _ = writeln!(
        s,
        "\n![alignment](figures/alignment.png)\n![distributions](figures/cosine-distributions.png)\n"
    );
    let _ = writeln!(s, "## 4.1 Sensor-identity probe (chance 33.3%)\n");
    let _ = writeln!(
        s,
        "| variant | ours | paper | ours, on directions only |\n|---|---|---|---|"
    );
    let _ = writeln!(
        s,
        "| untrained | {} | — | {} |",
        cell(&r.untrained.sensor_probe, true),
        cell(&r.untrained.sensor_probe_direction, true)
    );
    for v in &r.variants {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            v.objective.name(),
            cell(&v.summary.sensor_probe, true),
            paper_cell(v.paper.sensor_probe, true),
            cell(&v.summary.sensor_probe_direction, true)
        );
    }
    let _ = writeln!(
        s,
        "\nThe probe is fitted on the posterior means as they are, as the paper describes; \
         the last column fits it on the means scaled to unit length, the geometry the \
         alignment term acts on: it tells whether the sensors are told apart by the \
         latents' norms or by their directions."
    );
    let _ = writeln!(
        s,
        "\n![probe](figures/sensor-probe.png)\n![t-SNE](figures/tsne.png)\n"
    );
    let _ = writeln!(
        s,
        "## 4.2 Transitive D-F alignment (trained on D-E + E-F only)\n"
    );
    let _ = writeln!(s, "| variant | ours | paper |\n|---|---|---|");
    let _ = writeln!(
        s,
        "| untrained | {} | — |",
        cell(&r.untrained.transitive, false)
    );
    for v in &r.variants {
        let _ = writeln!(
            s,
            "| {} | {} | {} |",
            v.objective.name(),
            cell(&v.summary.transitive, false),
            paper_cell(v.paper.transitive, false)
        );
    }
    let _ = writeln!(s, "\n![transitive](figures/transitive.png)\n");
    let _ = writeln!(s, "## 4.3 Object classification on frozen latents\n");
    let _ = writeln!(
        s,
        "| variant | self (ours) | self (paper) | cross (ours) | cross (paper) |\n|---|---|---|---|---|"
    );
    let _ = writeln!(
        s,
        "| untrained | {} | — | {} | — |",
        cell(&r.untrained.object_self, true),
        cell(&r.untrained.object_cross, true)
    );
    for v in &r.variants {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} |",
            v.objective.name(),
            cell(&v.summary.object_self, true),
            paper_cell(v.paper.object_self, true),
            cell(&v.summary.object_cross, true),
            paper_cell(v.paper.object_cross, true)
        );
    }
    if let Some(c) = r
        .variants
        .iter()
        .flat_map(|v| v.seeds.iter().filter_map(|h| h.object_chance))
        .next()
    {
        let _ = writeln!(
            s,
            "\nChance: {:.1}% (one over the objects fitted).",
            c * 100.0
        );
    }
    let _ = writeln!(s, "\n![objects](figures/objects.png)\n");
    let _ = writeln!(
        s,
        "## 4.3 Reconstruction (L1, normalized units; cross: decoded from the nearest latent \
         of another sensor)\n"
    );
    let _ = writeln!(
        s,
        "| variant | self | cross | training-mean predictor |\n|---|---|---|---|"
    );
    for v in &r.variants {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            v.objective.name(),
            cell(&v.summary.recon_self, false),
            cell(&v.summary.recon_cross, false),
            cell(&v.summary.recon_mean_predictor, false)
        );
    }
    let _ = writeln!(
        s,
        "\nThe last column is the error of a decoder that always outputs the training mean, on \
         the same targets: a reconstruction below it has learned contact structure."
    );
    for v in &r.variants {
        if v.summary.recon_self.n > 0 {
            let _ = writeln!(
                s,
                "\n![reconstruction {0}](figures/reconstruction-{0}.png)",
                v.objective.name()
            );
        }
    }
    latent_section(&mut s, r);
    if let Some(sc) = &r.scaling {
        super::scaling::markdown(sc, &mut s);
    }
    if let Some(p) = &r.policy {
        // The study's own headings, one level down.
        let md = crate::imitation::tables::markdown(p).replace("\n#", "\n##");
        s.push('\n');
        s.push_str(md.strip_prefix('#').unwrap_or(&md));
        for setting in &p.study.tasks {
            let _ = writeln!(
                s,
                "\n![transfer {setting}](policy/figures/transfer-{setting}.png)"
            );
        }
    }
    if !r.stages.is_empty() {
        let _ = writeln!(
            s,
            "\n## Stages\n\n| stage | wall time when it ran | this invocation |\n|---|---|---|"
        );
        for st in &r.stages {
            let last = st
                .last_run_seconds
                .map_or("not recorded".to_string(), |t| format!("{t:.1} s"));
            let now = if st.skipped {
                "already finished"
            } else {
                "ran"
            };
            let _ = writeln!(s, "| {} | {last} | {now} |", st.stage);
        }
    }
    s
}
