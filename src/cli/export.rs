//! `tactx export-torch`: a finished run's encoders for PyTorch (see
//! [`crate::train::export_torch`] and `docs/export-torch.md`).

use std::path::PathBuf;

use anyhow::Result;
use clap::Args;

/// Arguments of `tactx export-torch`.
#[derive(Debug, Args)]
pub struct ExportTorchArgs {
    /// Training run folder (finished: its run.json and encoders/ exist).
    run: PathBuf,
    /// Output folder (created; the files of an earlier export in it are replaced).
    #[arg(long)]
    out: PathBuf,
}

/// Runs `tactx export-torch`.
pub fn export_torch(args: ExportTorchArgs) -> Result<()> {
    let done = crate::train::export_torch::export_run(&args.run, &args.out)?;
    for e in &done {
        println!(
            "{:<9} {} ({} tensors), {}",
            e.kind.name(),
            e.weights.display(),
            e.tensors,
            e.config.display()
        );
    }
    println!(
        "exported {} encoders of {} into {}",
        done.len(),
        args.run.display(),
        args.out.display()
    );
    Ok(())
}
