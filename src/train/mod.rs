//! TactX representation learning (the paper's Section 3 and Appendices B and C) in burn:
//! the per-sensor encoders and decoders ([`model`]), the exact objective ([`loss`]), the
//! training data read from a `tactx generate` folder ([`data`]), pairwise joint training with
//! resumable checkpoints ([`trainer`]), and per-sensor deployment of the trained encoders
//! ([`checkpoint`], [`encode`]).
//!
//! The model code never names a backend: tensors live on a runtime [`burn::tensor::Device`].
//! The default is burn's pure-Rust CPU backend (flex), which burn 0.22 recommends over the
//! deprecated ndarray backend; `--backend ndarray` (cargo feature `ndarray`) selects the
//! latter for comparison, and a GPU backend is one more feature and one more match arm in
//! [`Backend::device`].

mod batches;
pub mod checkpoint;
pub mod data;
pub mod diagnose;
pub mod encode;
pub mod export_torch;
pub mod loss;
pub mod model;
pub mod progress;
pub mod trainer;

use std::path::Path;

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};

pub use crate::config::train::TrainConfig;

/// burn's CPU backend draws every random initialization and dropout mask from one
/// process-wide generator. A stage that reseeds it and then draws holds this lock across
/// both ([`seeded`]), so trainings running at once in one process (the test harness's
/// threads) stay reproducible.
static DEVICE_RNG: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Runs `f` with `device`'s generator reseeded with `seed`, no other seeded draw of this
/// process in between.
pub fn seeded<T>(device: &burn::tensor::Device, seed: u64, f: impl FnOnce() -> T) -> T {
    let _guard = DEVICE_RNG.lock().unwrap_or_else(|e| e.into_inner());
    device.seed(seed);
    f()
}

/// Builds a module with `init` and draws every parameter under [`seeded`]'s lock.
///
/// burn initializes a parameter lazily, on its first use, so a module built inside
/// [`seeded`] alone would draw later, from whatever state the generator is in then (another
/// thread may have reseeded it). Each parameter is drawn here, in module order, before the
/// lock is released. Modules built only to load a file into stay lazy and draw nothing.
pub fn seeded_init<M: burn::module::Module>(
    device: &burn::tensor::Device,
    seed: u64,
    init: impl FnOnce() -> M,
) -> M {
    use burn::module::{ModuleVisitor, Param};
    use burn::tensor::{Bool, Int, Tensor};
    struct Draw;
    impl ModuleVisitor for Draw {
        fn visit_float<const D: usize>(&mut self, p: &Param<Tensor<D>>) {
            let _ = p.val();
        }
        fn visit_int<const D: usize>(&mut self, p: &Param<Tensor<D, Int>>) {
            let _ = p.val();
        }
        fn visit_bool<const D: usize>(&mut self, p: &Param<Tensor<D, Bool>>) {
            let _ = p.val();
        }
    }
    seeded(device, seed, || {
        let module = init();
        module.visit(&mut Draw);
        module
    })
}

/// The burn backend that runs the model.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// burn's pure-Rust CPU backend (the default).
    Flex,
    /// burn's ndarray CPU backend (deprecated in burn 0.22; cargo feature `ndarray`).
    Ndarray,
    /// burn's wgpu backend on the first discrete GPU (cargo feature `wgpu`: Vulkan on Linux
    /// and Windows, Metal on macOS; builds anywhere, needs a GPU driver at run time).
    Wgpu,
    /// burn's CUDA backend on GPU 0 (cargo feature `cuda`: its build downloads cubecl's LLVM
    /// bundle, so it needs network access at build time; an NVIDIA driver at run time).
    Cuda,
    /// burn's LibTorch backend on the CPU (cargo feature `libtorch`, deprecated by burn
    /// 0.22): PyTorch's own kernels under burn's autodiff; builds against a PyTorch 2.9.0
    /// install (`LIBTORCH_USE_PYTORCH=1`, `docs/speed.md`).
    Libtorch,
}

impl Backend {
    /// The inference device of this backend (`.autodiff()` gives the training one).
    pub fn device(self) -> Result<burn::tensor::Device> {
        match self {
            Backend::Flex => Ok(burn::tensor::Device::flex()),
            // Deprecated by burn 0.22; kept selectable so the two CPU backends can be compared.
            #[cfg(feature = "ndarray")]
            #[allow(deprecated)]
            Backend::Ndarray => Ok(burn::tensor::Device::ndarray()),
            #[cfg(not(feature = "ndarray"))]
            Backend::Ndarray => {
                bail!("the ndarray backend is not in this build; rebuild with `--features ndarray`")
            }
            #[cfg(feature = "wgpu")]
            Backend::Wgpu => Ok(burn::tensor::Device::wgpu(
                burn::tensor::DeviceKind::DiscreteGpu(0),
            )),
            #[cfg(not(feature = "wgpu"))]
            Backend::Wgpu => {
                bail!("the wgpu backend is not in this build; rebuild with `--features wgpu`")
            }
            #[cfg(feature = "cuda")]
            Backend::Cuda => Ok(burn::tensor::Device::cuda(0)),
            #[cfg(not(feature = "cuda"))]
            Backend::Cuda => {
                bail!("the CUDA backend is not in this build; rebuild with `--features cuda`")
            }
            #[cfg(feature = "libtorch")]
            #[allow(deprecated)]
            Backend::Libtorch => Ok(burn::tensor::Device::libtorch()),
            #[cfg(not(feature = "libtorch"))]
            Backend::Libtorch => bail!(
                "the LibTorch backend is not in this build; rebuild with `--features libtorch` \
                 (docs/speed.md)"
            ),
        }
    }
}

/// Writes `v` as pretty JSON, atomically.
pub(crate) fn write_json<T: Serialize>(path: &Path, v: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(v)?;
    crate::dataset::atomic::write(path, text.as_bytes())
        .with_context(|| format!("{}: cannot write", path.display()))
}

/// Reads a JSON file; a bad field is named with its path.
pub(crate) fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    serde_path_to_error::deserialize(de)
        .map_err(|e| anyhow::anyhow!("{}: field `{}`: {}", path.display(), e.path(), e.inner()))
}
