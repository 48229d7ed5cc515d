//! Training through burn's autodiff and AdamW: a tiny ACT overfits one batch, and the tactile
//! backbone can be given its own learning rate.

use std::time::Instant;

use crate::common::*;
use act::{ActConfig, act_loss};
use burn::grad_clipping::GradientClippingConfig;
use burn::lr_scheduler::module_lr_scheduler::ModuleLrScheduler;
use burn::optim::{AdamWConfig, GradientsParams, ModuleOptimizer};
use burn::prelude::*;

fn adamw() -> ModuleOptimizer {
    AdamWConfig::new()
        .with_weight_decay(1e-4)
        .with_grad_clipping(Some(GradientClippingConfig::Norm(10.0)))
        .init()
}

fn scalar(t: &Tensor<1>) -> f64 {
    t.clone().into_scalar::<f32>() as f64
}

/// A tiny ACT (dropout off, so the number measured is the fit and not dropout noise) overfits a
/// fixed batch of 4 with the paper's KL weight 10: L1 falls by 10x within 300 AdamW steps.
#[test]
fn a_tiny_act_overfits_one_batch() {
    let t0 = Instant::now();
    let device = Device::flex().autodiff();
    device.seed(7);
    let cfg = ActConfig {
        dropout: 0.0,
        ..ActConfig::tiny()
    };
    let mut model = cfg.init(&device);
    let mut optim = adamw();
    let x = input(&cfg, 4, 1, &device);
    let t = target(&cfg, &[8, 8, 6, 3], 2, &device);
    let mut first = None;
    let mut recent = Vec::new();
    let steps = 300;
    for step in 0..steps {
        let out = model.forward(x.clone(), Some(&t));
        let l = act_loss(&out, &t, 10.0);
        let l1 = scalar(&l.l1);
        assert!(l1.is_finite(), "step {step}: L1 {l1}");
        first.get_or_insert(l1);
        if step >= steps - 10 {
            recent.push(l1);
        }
        let grads = GradientsParams::from_grads(l.total.backward(), &model);
        model = optim.step(1e-3, model, grads);
    }
    let first = first.unwrap();
    let last = recent.iter().sum::<f64>() / recent.len() as f64;
    eprintln!(
        "overfit: L1 {first:.4} -> {last:.4} in {steps} steps, {:.1} s",
        t0.elapsed().as_secs_f64()
    );
    assert!(last < first / 10.0, "L1 {first} -> {last}");
}

/// burn 0.22's per-group learning rates: with the tactile backbone's group at lr 0 one AdamW
/// step leaves it exactly as it was while the rest of the model moves; frozen batch norm does
/// not move either (neither its statistics nor its affine parameters).
#[test]
fn the_tactile_backbone_takes_its_own_learning_rate() {
    let device = Device::flex().autodiff();
    let cfg = ActConfig {
        tactile: tactile_image(),
        ..ActConfig::tiny()
    };
    let model = cfg.init(&device);
    let group = model
        .tactile_backbone_group()
        .expect("image tactile has a backbone");
    let mut lr = ModuleLrScheduler::new(1e-3).with_group(group, 0.0);
    let mut optim = adamw();

    let tb = |m: &act::Act| {
        to_vec(
            &m.tactile_backbone.as_ref().unwrap().layer1[0]
                .conv1
                .weight
                .val(),
        )
    };
    let cam = |m: &act::Act| to_vec(&m.camera_backbone.layer1[0].conv1.weight.val());
    let bn_mean = |m: &act::Act| to_vec(&m.camera_backbone.layer2[0].bn1.running_mean.value());
    let bn_gamma = |m: &act::Act| to_vec(&m.camera_backbone.layer2[0].bn1.gamma.val());
    let head = |m: &act::Act| to_vec(&m.action_head.weight.val());
    let before = (
        tb(&model),
        cam(&model),
        bn_mean(&model),
        bn_gamma(&model),
        head(&model),
    );

    let x = input(&cfg, 2, 1, &device);
    let t = target(&cfg, &[8, 5], 2, &device);
    let out = model.forward(x, Some(&t));
    let l = act_loss(&out, &t, 10.0);
    let grads = GradientsParams::from_grads(l.total.backward(), &model);
    // The tactile backbone did receive gradients: only the learning rate keeps it still.
    let tb_id = model.tactile_backbone.as_ref().unwrap().layer1[0]
        .conv1
        .weight
        .id;
    assert!(
        grads.get::<4>(tb_id).is_some(),
        "no gradient reached the tactile backbone"
    );
    let model = optim.step(lr.step(), model, grads);

    assert_eq!(tb(&model), before.0, "the lr-0 group moved");
    assert_ne!(cam(&model), before.1, "the camera backbone did not train");
    assert_ne!(head(&model), before.4, "the action head did not train");
    assert_eq!(
        bn_mean(&model),
        before.2,
        "frozen batch norm updated its statistics"
    );
    assert_eq!(
        bn_gamma(&model),
        before.3,
        "frozen batch norm trained its scale"
    );
}

/// A model taken to `valid()` and back with `train()` (what resuming from a loaded policy
/// does) trains again: dropout active, gradients flowing, batch norm still frozen.
#[test]
fn valid_then_train_restores_training_but_keeps_batch_norm_frozen() {
    let device = Device::flex().autodiff();
    let cfg = ActConfig {
        dropout: 0.3,
        ..ActConfig::tiny()
    };
    let model = cfg.init(&device).valid().train();
    let x = input(&cfg, 2, 1, &device);
    let a = model.forward(x.clone(), None).actions;
    let b = model.forward(x.clone(), None).actions;
    assert!(
        max_abs_diff(&a, &b) > 1e-5,
        "dropout inactive after train()"
    );

    let bn = |m: &act::Act| {
        let l = &m.camera_backbone.layer1[1].bn2;
        (to_vec(&l.running_var.value()), to_vec(&l.gamma.val()))
    };
    let conv = |m: &act::Act| to_vec(&m.camera_backbone.layer1[1].conv2.weight.val());
    let (bn0, conv0) = (bn(&model), conv(&model));
    let t = target(&cfg, &[8, 8], 2, &device);
    let l = act_loss(&model.forward(x, Some(&t)), &t, 10.0);
    let grads = GradientsParams::from_grads(l.total.backward(), &model);
    let model = adamw().step(1e-3, model, grads);
    assert_ne!(conv(&model), conv0, "no training after valid().train()");
    assert_eq!(bn(&model), bn0, "batch norm unfrozen by valid().train()");
}
