//! The `tactx` command line: parses the arguments and hands each command to its runner in
//! [`tactx::cli`].

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use tactx::cli;

/// TactX harness: simulated paired tactile data for the Daimon (vision-based), eFlesh
/// (magnetic) and FlexiTac (resistive) sensors.
#[derive(Debug, Parser)]
#[command(name = "tactx", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Press one indentor into one sensor model and summarize the signal it gives.
    ///
    /// The indentor is centred on the pad (or moved by --offset) and pressed along the pad
    /// normal, either to a given approach (--depth) or with a given normal force (--force);
    /// the model finds the other through its own contact stiffness. Prints the
    /// observation's summary as a table, or as JSON with --json.
    Probe(cli::probe::ProbeArgs),
    /// Grasp every indentor in each of the six mounting configurations and summarize both
    /// fingers' signals (the CI-scale end-to-end run of the physics and sensor models).
    ///
    /// Each trajectory follows the paper's scripted protocol (approach, contact, stable grasp,
    /// release, withdraw) with its contact point, rotation, grasp force and lift drawn from
    /// the preset's seed; trajectories run in parallel and give the same result whatever the
    /// thread count.
    Grasp(cli::data::GraspArgs),
    /// Generate the paired dataset of a preset: the six mounting configurations over the
    /// catalogue, both fingers' observations, contact labels and the episode-level split,
    /// as safetensors shards (one per trajectory) and a JSON manifest.
    ///
    /// Deterministic: the same preset gives byte-identical files whatever the thread count.
    /// An interrupted run resumes: finished shards are kept and the manifest is written last.
    /// With --shard K/N only part K of N is written (one task of an array job); `tactx merge`
    /// joins the parts.
    Generate(cli::data::GenerateArgs),
    /// Merge the parts of a dataset generated with `tactx generate --shard K/N` into one:
    /// checks that every part of the same preset is there once and every trajectory with it,
    /// links the shards (no copies) and writes the one manifest, last. The result equals an
    /// unsharded run's folder file for file.
    Merge(cli::data::MergeArgs),
    /// Show one trajectory of a dataset in rerun, on a per-frame timeline: pads and indentor
    /// with their poses, contact forces, Daimon depth and shear images, the eFlesh field
    /// (arrows and values per magnetometer), the FlexiTac grid. Given a demonstrations
    /// folder, one episode: the arm and objects, both cameras, each pad's force, every
    /// tactile signal, the actions and the expert's phase, simulated again and checked
    /// action by action against the recording.
    ///
    /// With --save the recording is written to a file and no viewer is needed; without it a
    /// rerun viewer is spawned (the `rerun` binary must be on PATH).
    #[cfg(feature = "rerun")]
    View(cli::data::ViewArgs),
    /// Train TactX on a paired dataset: the three encoder/decoder pairs, pairwise joint
    /// training with the preset's objective, per-epoch losses (each term, train and val) to
    /// the terminal, RUN/metrics.jsonl and RUN/train.rrd, checkpoints in RUN/checkpoints, and
    /// at the end RUN/model.safetensors and one encoder per sensor in RUN/encoders.
    ///
    /// Deterministic for a seed; --resume continues an interrupted run from its last
    /// checkpoint to the same result as an uninterrupted run.
    Train(cli::learn::TrainArgs),
    /// Encode every frame of a dataset with a run's trained encoders (each sensor's loaded
    /// on its own) and write the posterior means with their sensor, finger, pair dataset,
    /// trajectory, frame, object, split and contact label as one safetensors file.
    Encode(cli::learn::EncodeArgs),
    /// Evaluate a finished training run on frozen posterior means (the paper's Sections 4.1
    /// to 4.3): positive-pair cosine, the linear sensor-identity probe, transitive D-F
    /// alignment, object classification self and cross sensor, self- and cross-
    /// reconstruction, and t-SNE, each for the trained encoders and for the untrained ones.
    ///
    /// Writes RUN/eval/evaluation.json, figures (cosines.png, tsne.png, reconstruction.png)
    /// and RUN/eval/evaluation.rrd.
    Evaluate(cli::learn::EvaluateArgs),
    /// The paper's whole representation study from one preset: generate the paired dataset,
    /// train the four objective variants and the transitive-test models, evaluate them, and
    /// write OUT/report.md, OUT/report.json, OUT/figures/*.png and OUT/report.rrd with our
    /// numbers beside the paper's.
    ///
    /// Resumable: finished stages are skipped on a rerun, and an interrupted stage restarts
    /// from its last durable state.
    Reproduce(cli::learn::ReproduceArgs),
    /// Emulate a real device: grasp trajectories of the chosen indentors are simulated at the
    /// device's rate and each frame is sent in the device's wire format, so tools written for
    /// the device read it. eFlesh (AnySkin board) and FlexiTac go out on a pseudo-terminal;
    /// Daimon's depth and shear fields on the TactX frame stream, on a local socket.
    ///
    /// Prints the device path (for Daimon, waits for a reader to connect), waits --delay
    /// seconds, then streams --episodes trajectories (cycling over the indentors; forever
    /// without --episodes), each after --idle seconds of rest frames.
    Emulate(cli::devices::EmulateArgs),
    /// Record paired data from two real sensors into a dataset that `tactx train` reads.
    ///
    /// Both devices are zeroed (keep them untouched for the first second), read on one host
    /// clock and paired by nearest timestamp at --rate; each grasp becomes one trajectory
    /// (from --lead seconds before the first contact frame to --lead after the last, once
    /// contact has been off for --gap), labelled with the contact gate of generated data
    /// and appended to --out with its mounting (left, right) and object. Ctrl-C ends the
    /// open trajectory cleanly; every trajectory is on disk as soon as it closes.
    Record(cli::devices::RecordArgs),
    /// Write scripted demonstrations of one manipulation task (the policy stage): the
    /// expert, with touch (or without, --no-touch), acting from a noisy pose estimate; each
    /// episode observed through every sensor of [demos] on both fingers, with the padded
    /// state and action at each control step, as one safetensors file per episode and
    /// demos.json. Failed episodes are kept and flagged.
    ///
    /// Deterministic: byte-identical files at any thread count. A rerun keeps finished
    /// episodes; the manifest is written last.
    Demos(cli::tasks::DemosArgs),
    /// Export demonstrations as a LeRobot v3.0 dataset (parquet frames with the state,
    /// action, both camera images and one sensor's tactile channels; meta/info.json,
    /// stats.json, tasks and episodes), so LeRobot's own policies can train on them.
    ExportLerobot(cli::tasks::ExportLerobotArgs),
    /// Export a finished run's three encoders for PyTorch: DIR/<sensor>.safetensors in
    /// PyTorch's naming and layout (load_state_dict(strict=True) into the modules of
    /// python/tactx_torch.py), DIR/<sensor>.json with the architecture, the input
    /// normalization and the source, and DIR/manifest.json (docs/export-torch.md).
    ExportTorch(cli::export::ExportTorchArgs),
    /// ACT policies (the paper's Section 4.4): `tactx policy train` on demonstrations seen
    /// through one sensor, `tactx policy eval` in closed loop with any sensor.
    #[command(subcommand)]
    Policy(cli::policy::PolicyCommand),
    /// Run a policy in closed loop on a task and score it: success per episode and a summary
    /// table. Rollout episodes never share a scene with demonstrations.
    Rollout(cli::tasks::RolloutArgs),
}

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Command::Probe(args) => cli::probe::run(args),
        Command::Grasp(args) => cli::data::grasp(args),
        Command::Generate(args) => cli::data::generate(args),
        Command::Merge(args) => cli::data::merge(args),
        #[cfg(feature = "rerun")]
        Command::View(args) => cli::data::view(args),
        Command::Train(args) => cli::learn::train(args),
        Command::Encode(args) => cli::learn::encode(args),
        Command::Evaluate(args) => cli::learn::evaluate(args),
        Command::Reproduce(args) => cli::learn::reproduce(args),
        Command::Emulate(args) => cli::devices::emulate(args),
        Command::Record(args) => cli::devices::record(args),
        Command::Demos(args) => cli::tasks::demos(args),
        Command::Rollout(args) => cli::tasks::rollout(args),
        Command::ExportLerobot(args) => cli::tasks::export_lerobot(args),
        Command::Policy(cmd) => cli::policy::run(cmd),
        Command::ExportTorch(args) => cli::export::export_torch(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
