//! What a training run shows while it runs: one terminal line per epoch, and the losses and
//! latent diagnostics as rerun scalar plots.

#[cfg(feature = "rerun")]
use std::path::Path;

#[cfg(feature = "rerun")]
use anyhow::Result;

use super::diagnose;
use super::trainer::{EpochMetrics, TermMeans};

/// One terminal line per epoch: every term, train and val.
pub fn epoch_line(m: &EpochMetrics) -> String {
    let fmt = |t: &TermMeans| {
        let r = match (t.recon_self, t.recon_cross) {
            (Some(s), Some(c)) => format!("self {s:.4} cross {c:.4} "),
            _ => String::new(),
        };
        format!(
            "{r}align {:.4} kl {:.3} total {:.4} cos {:.3}",
            t.align, t.kl, t.total, t.cosine
        )
    };
    let mut s = format!(
        "epoch {:>4}  alpha {:.3} beta {:.3}  train {:.4}  val {:.4}  ({:.1} s)",
        m.epoch + 1,
        m.weights.align,
        m.weights.kl,
        m.train_total,
        m.val_total,
        m.seconds
    );
    for (name, t) in &m.train {
        s.push_str(&format!("\n  {name} train: {}", fmt(t)));
        if let Some(v) = m.val.get(name) {
            s.push_str(&format!("\n  {name} val:   {}", fmt(v)));
        }
    }
    if let Some(l) = &m.latent {
        for line in diagnose::lines(l) {
            s.push('\n');
            s.push_str(&line);
        }
    }
    s
}

/// The losses as rerun scalar plots, on an `epoch` timeline.
#[cfg(feature = "rerun")]
pub fn record_losses(history: &[EpochMetrics], path: &Path) -> Result<()> {
    let (rec, tmp) = crate::recording::create("tactx_train", path)?;
    for m in history {
        rec.set_time_sequence("epoch", m.epoch as i64);
        rec.log("loss/train/total", &rerun::Scalars::single(m.train_total))?;
        rec.log("loss/val/total", &rerun::Scalars::single(m.val_total))?;
        rec.log("weights/alpha", &rerun::Scalars::single(m.weights.align))?;
        rec.log("weights/beta", &rerun::Scalars::single(m.weights.kl))?;
        for (split, map) in [("train", &m.train), ("val", &m.val)] {
            for (pair, t) in map {
                let mut terms = vec![
                    ("align", t.align),
                    ("kl", t.kl),
                    ("total", t.total),
                    ("cosine", t.cosine),
                ];
                if let (Some(s), Some(c)) = (t.recon_self, t.recon_cross) {
                    terms.push(("recon_self", s));
                    terms.push(("recon_cross", c));
                }
                for (name, v) in terms {
                    rec.log(
                        format!("loss/{split}/{pair}/{name}"),
                        &rerun::Scalars::single(v),
                    )?;
                }
            }
        }
        if let Some(l) = &m.latent {
            for (split, per) in [("train", &l.train), ("val", &l.val)] {
                for (kind, d) in per.iter() {
                    let Some(d) = d else { continue };
                    let base = format!("latent/{split}/{}", kind.name());
                    let mut values = vec![
                        ("kl", d.kl),
                        ("active_units", d.active_units as f64),
                        ("mu_norm", d.mu_norm),
                        ("sigma2", d.sigma2),
                        ("recon_mean_predictor", d.recon_mean_predictor),
                    ];
                    if let Some(r) = d.recon_self {
                        values.push(("recon_self", r));
                    }
                    for (name, v) in values {
                        rec.log(format!("{base}/{name}"), &rerun::Scalars::single(v))?;
                    }
                    for (k, v) in d.kl_per_dim.iter().enumerate() {
                        rec.log(format!("{base}/kl_dim/{k:02}"), &rerun::Scalars::single(*v))?;
                    }
                }
            }
        }
    }
    crate::recording::finish(rec, tmp, path)
}
