//! `ResNet::load_torchvision`: a checkpoint in torchvision's `resnet18` state-dict naming,
//! written here with the safetensors crate (nothing is downloaded), loads into the backbone.

use std::collections::BTreeMap;
use std::path::Path;

use act::{ResNetConfig, TorchvisionLoadError};
use burn::prelude::*;
use safetensors::Dtype;
use safetensors::tensor::TensorView;

/// torchvision's state-dict keys and shapes of a ResNet of `cfg`'s layout, with its
/// classifier (`fc`, 1000 classes) and batch-norm counters.
fn torchvision_keys(cfg: &ResNetConfig) -> Vec<(String, Vec<usize>)> {
    let mut keys = Vec::new();
    let bn = |keys: &mut Vec<(String, Vec<usize>)>, p: &str, c: usize| {
        for k in ["weight", "bias", "running_mean", "running_var"] {
            keys.push((format!("{p}.{k}"), vec![c]));
        }
        keys.push((format!("{p}.num_batches_tracked"), vec![]));
    };
    let w0 = cfg.widths[0];
    keys.push(("conv1.weight".into(), vec![w0, 3, 7, 7]));
    bn(&mut keys, "bn1", w0);
    let mut cin = w0;
    for s in 0..4 {
        let w = cfg.widths[s];
        for b in 0..cfg.blocks[s] {
            let p = format!("layer{}.{b}", s + 1);
            keys.push((format!("{p}.conv1.weight"), vec![w, cin, 3, 3]));
            bn(&mut keys, &format!("{p}.bn1"), w);
            keys.push((format!("{p}.conv2.weight"), vec![w, w, 3, 3]));
            bn(&mut keys, &format!("{p}.bn2"), w);
            if b == 0 && (s > 0 || cin != w) {
                keys.push((format!("{p}.downsample.0.weight"), vec![w, cin, 1, 1]));
                bn(&mut keys, &format!("{p}.downsample.1"), w);
            }
            cin = w;
        }
    }
    keys.push(("fc.weight".into(), vec![1000, cin]));
    keys.push(("fc.bias".into(), vec![1000]));
    keys
}

/// Distinct values per key; variances positive.
fn values_of(key: &str, n: usize) -> Vec<f32> {
    let salt = key
        .bytes()
        .fold(7u64, |h, b| h.wrapping_mul(31).wrapping_add(b as u64));
    let v = crate::common::values(n, salt);
    if key.ends_with("running_var") {
        v.into_iter().map(|x| x.abs() + 0.5).collect()
    } else {
        v.into_iter().map(|x| 0.2 * x).collect()
    }
}

/// Writes the checkpoint and returns the float values by key.
fn write(path: &Path, keys: &[(String, Vec<usize>)]) -> BTreeMap<String, Vec<f32>> {
    let mut floats = BTreeMap::new();
    let mut bytes: Vec<(String, Vec<usize>, Dtype, Vec<u8>)> = Vec::new();
    for (k, shape) in keys {
        if k.ends_with("num_batches_tracked") {
            bytes.push((
                k.clone(),
                shape.clone(),
                Dtype::I64,
                100i64.to_le_bytes().to_vec(),
            ));
        } else {
            let v = values_of(k, shape.iter().product());
            bytes.push((
                k.clone(),
                shape.clone(),
                Dtype::F32,
                v.iter().flat_map(|x| x.to_le_bytes()).collect(),
            ));
            floats.insert(k.clone(), v);
        }
    }
    let views: Vec<(String, TensorView<'_>)> = bytes
        .iter()
        .map(|(k, s, d, b)| (k.clone(), TensorView::new(*d, s.clone(), b).unwrap()))
        .collect();
    std::fs::write(path, safetensors::serialize(views, None).unwrap()).unwrap();
    floats
}

#[test]
fn a_torchvision_checkpoint_loads_into_the_backbone() {
    let d = Device::flex();
    let cfg = ResNetConfig::tiny();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("resnet.safetensors");
    let keys = torchvision_keys(&cfg);
    let file = write(&path, &keys);

    let fresh = cfg.init(&d);
    let mut net = cfg.init(&d);
    let x = crate::common::tensor([2, 3, 64, 64], 5, &d);
    let before = fresh.forward(x.clone());
    let report = net.load_torchvision(&path).unwrap();

    // Everything but fc.* and the counters is applied.
    let counters = keys
        .iter()
        .filter(|(k, _)| k.ends_with("num_batches_tracked"))
        .count();
    assert_eq!(report.applied.len(), keys.len() - counters - 2);
    assert_eq!(report.ignored.len(), counters + 2, "{:?}", report.ignored);
    assert!(report.ignored.iter().any(|k| k == "fc.weight"));

    let vals = |t: Tensor<1>| crate::common::to_vec(&t);
    assert_eq!(vals(net.bn1.gamma.val()), file["bn1.weight"]);
    assert_eq!(vals(net.bn1.beta.val()), file["bn1.bias"]);
    assert_eq!(vals(net.bn1.running_mean.value()), file["bn1.running_mean"]);
    let ds = net.layer2[0]
        .downsample
        .as_ref()
        .expect("layer2.0 projects");
    assert_eq!(
        vals(ds.bn.running_var.value()),
        file["layer2.0.downsample.1.running_var"]
    );
    assert_eq!(
        crate::common::to_vec(&ds.conv.weight.val()),
        file["layer2.0.downsample.0.weight"]
    );
    assert_eq!(
        crate::common::to_vec(&net.layer3[1].conv2.weight.val()),
        file["layer3.1.conv2.weight"]
    );
    assert_eq!(
        crate::common::to_vec(&net.conv1.weight.val()),
        file["conv1.weight"]
    );
    assert!(net.is_batch_norm_frozen(), "loading unfroze batch norm");

    let after = net.forward(x);
    assert_eq!(after.dims(), before.dims());
    assert!(crate::common::max_abs_diff(&before, &after) > 1e-4);
}

#[test]
fn a_checkpoint_of_another_architecture_is_refused() {
    let d = Device::flex();
    let cfg = ResNetConfig::tiny();
    let dir = tempfile::tempdir().unwrap();

    // Another width: shapes differ.
    let wide = ResNetConfig {
        widths: [4, 8, 8, 32],
        ..cfg.clone()
    };
    let p = dir.path().join("wide.safetensors");
    write(&p, &torchvision_keys(&wide));
    let err = cfg.init(&d).load_torchvision(&p).unwrap_err();
    assert!(
        matches!(
            err,
            TorchvisionLoadError::Refused { .. } | TorchvisionLoadError::Store { .. }
        ),
        "{err}"
    );

    // A tensor missing.
    let mut keys = torchvision_keys(&cfg);
    keys.retain(|(k, _)| k != "layer4.1.bn2.running_var");
    let p = dir.path().join("missing.safetensors");
    write(&p, &keys);
    let err = cfg.init(&d).load_torchvision(&p).unwrap_err();
    match err {
        TorchvisionLoadError::Missing { missing, .. } => {
            assert_eq!(missing, vec!["layer4.1.bn2.running_var".to_string()])
        }
        e => panic!("{e}"),
    }

    // A deeper network (ResNet-34 layout has layer1.2): keys this backbone lacks.
    let deeper = ResNetConfig {
        blocks: [3, 2, 2, 2],
        ..cfg.clone()
    };
    let p = dir.path().join("deeper.safetensors");
    write(&p, &torchvision_keys(&deeper));
    let err = cfg.init(&d).load_torchvision(&p).unwrap_err();
    match err {
        TorchvisionLoadError::Unexpected { unused, .. } => {
            assert!(
                unused.iter().all(|k| k.starts_with("layer1.2.")),
                "{unused:?}"
            )
        }
        e => panic!("{e}"),
    }
}
