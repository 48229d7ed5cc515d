//! Forward-pass properties of the tiny ACT: token streams, the CVAE padding mask, the decoder
//! layer that is read, deterministic inference.

use crate::common::*;
use act::{ActConfig, TactileConfig, batch_norm_parameter_count, parameter_count};
use burn::module::Module;
use burn::prelude::*;
use burn::tensor::Distribution;

fn dev() -> Device {
    Device::flex()
}

#[test]
fn token_streams_have_their_shapes_for_every_tactile_input() {
    let d = dev();
    let b = 2;
    // Tiny ResNet: 64 x 96 camera images -> 2 x 3 maps; 32 x 48 tactile images -> 1 x 2.
    let camera_tokens = 2 * (2 * 3);
    for (tactile, tactile_tokens, extra_pos) in [
        (TactileConfig::None, 0, 0),
        (tactile_image(), 2 * 2, 0),
        (tactile_vector(), 2, 2),
    ] {
        let cfg = ActConfig {
            tactile: tactile.clone(),
            ..ActConfig::tiny()
        };
        let act = cfg.init(&d);
        let h = cfg.hidden_dim;
        assert_eq!(
            act.additional_pos_embed.weight.dims(),
            [2 + extra_pos, h],
            "{tactile:?}"
        );

        let target = target(&cfg, &[cfg.chunk, 3], 7, &d);
        let cvae = act
            .cvae
            .tokens(input(&cfg, b, 1, &d).state, target.actions.clone());
        assert_eq!(cvae.dims(), [b, 2 + cfg.chunk, h]);

        let z = Tensor::zeros([b, cfg.latent_dim], &d);
        let t = act.observation_tokens(input(&cfg, b, 1, &d), z);
        let n = 2 + tactile_tokens + camera_tokens;
        assert_eq!(t.src.dims(), [b, n, h], "{tactile:?}");
        assert_eq!(t.pos.dims(), [b, n, h]);
        assert_eq!(t.non_image, 2 + extra_pos);
        assert_eq!(t.camera, camera_tokens);
        assert_eq!(t.tactile, tactile_tokens);

        let out = act.forward(input(&cfg, b, 1, &d), Some(&target));
        assert_eq!(out.actions.dims(), [b, cfg.chunk, cfg.action_dim]);
        assert_eq!(out.mu.unwrap().dims(), [b, cfg.latent_dim]);
        assert_eq!(out.log_var.unwrap().dims(), [b, cfg.latent_dim]);
        let out = act.forward(input(&cfg, b, 1, &d), None);
        assert_eq!(out.actions.dims(), [b, cfg.chunk, cfg.action_dim]);
        assert!(out.mu.is_none() && out.log_var.is_none());
    }
}

/// The tactile tokens reach the output: another tactile signal, another action chunk.
#[test]
fn tactile_inputs_change_the_prediction() {
    let d = dev();
    for tactile in [tactile_image(), tactile_vector()] {
        let cfg = ActConfig {
            tactile,
            ..ActConfig::tiny()
        };
        let act = cfg.init(&d);
        let a = input(&cfg, 2, 1, &d);
        let mut other = input(&cfg, 2, 1, &d);
        other.tactile = input(&cfg, 2, 50, &d).tactile;
        let ya = act.forward(a, None).actions;
        let yb = act.forward(other, None).actions;
        assert!(max_abs_diff(&ya, &yb) > 1e-5);
    }
}

/// Wider state and longer, wider action targets (the data pads to 128) read as their leading
/// block.
#[test]
fn padded_data_widths_read_as_the_leading_block() {
    let d = dev();
    let cfg = ActConfig::tiny();
    let act = cfg.init(&d);
    let x = input(&cfg, 2, 1, &d);
    let t = target(&cfg, &[5, 8], 2, &d);
    let (mu, _) = act.posterior(x.state.clone(), &t);
    let wide_state = Tensor::cat(vec![x.state.clone(), tensor([2, 120], 9, &d)], 1);
    let wide_actions = Tensor::cat(
        vec![
            Tensor::cat(
                vec![t.actions.clone(), tensor([2, cfg.chunk, 120], 10, &d)],
                2,
            ),
            tensor([2, 4, cfg.action_dim + 120], 11, &d),
        ],
        1,
    );
    let wide = act::ActTarget {
        actions: wide_actions,
        valid: Tensor::cat(vec![t.valid.clone(), Tensor::ones([2, 4], &d)], 1),
    };
    let (mu_wide, _) = act.posterior(wide_state.clone(), &wide);
    assert_eq!(to_vec(&mu), to_vec(&mu_wide));
    let y = act.forward(x.clone(), None).actions;
    let y_wide = act
        .forward(
            act::ActInput {
                state: wide_state,
                ..x
            },
            None,
        )
        .actions;
    assert_eq!(to_vec(&y), to_vec(&y_wide));
}

#[test]
fn padded_action_steps_are_masked_out_of_the_cvae_encoder() {
    let d = dev();
    let cfg = ActConfig::tiny();
    let act = cfg.init(&d);
    let state = input(&cfg, 2, 1, &d).state;
    // Sample 0 has 5 valid steps of 8; sample 1 all 8.
    let t = target(&cfg, &[5, cfg.chunk], 3, &d);
    let (mu, lv) = act.posterior(state.clone(), &t);

    let a = cfg.action_dim;
    let mut actions = to_vec(&t.actions);
    // Padded steps 5..8 of sample 0 take wild values.
    for step in 5..cfg.chunk {
        for j in 0..a {
            actions[step * a + j] = 50.0 * (j as f32 + 1.0) - 7.0 * step as f32;
        }
    }
    let padded_changed = act::ActTarget {
        actions: Tensor::from_data(TensorData::new(actions.clone(), t.actions.dims()), &d),
        valid: t.valid.clone(),
    };
    let (mu2, lv2) = act.posterior(state.clone(), &padded_changed);
    assert!(
        max_abs_diff(&mu, &mu2) < 1e-6,
        "{}",
        max_abs_diff(&mu, &mu2)
    );
    assert!(max_abs_diff(&lv, &lv2) < 1e-6);

    // A valid step (sample 0, step 2) does change the posterior.
    actions[2 * a] += 1.0;
    let valid_changed = act::ActTarget {
        actions: Tensor::from_data(TensorData::new(actions, t.actions.dims()), &d),
        valid: t.valid.clone(),
    };
    let (mu3, lv3) = act.posterior(state, &valid_changed);
    let row0 = |x: &Tensor<2>| to_vec(&x.clone().narrow(0, 0, 1));
    let diff: f32 = row0(&mu2)
        .iter()
        .zip(row0(&mu3))
        .chain(row0(&lv2).iter().zip(row0(&lv3)))
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f32::max);
    assert!(
        diff > 1e-5,
        "a valid action step did not reach the posterior"
    );
}

fn perturb_last_decoder_layer(mut act: act::Act) -> act::Act {
    let last = act.decoder.layers.len() - 1;
    let l = &mut act.decoder.layers[last];
    l.ffn.linear2.weight = l
        .ffn
        .linear2
        .weight
        .clone()
        .map(|w| w.clone() + w.random_like(Distribution::Normal(0.0, 0.5)));
    l.cross_attn.value.weight = l
        .cross_attn
        .value
        .weight
        .clone()
        .map(|w| w.clone() + w.random_like(Distribution::Normal(0.0, 0.5)));
    act
}

#[test]
fn first_decoder_layer_only_changes_which_layer_is_read() {
    let d = dev();
    for first_only in [false, true] {
        let cfg = ActConfig {
            first_decoder_layer_only: first_only,
            ..ActConfig::tiny()
        };
        let act = cfg.init(&d);
        let before = act.forward(input(&cfg, 2, 1, &d), None).actions;
        let act = perturb_last_decoder_layer(act);
        let after = act.forward(input(&cfg, 2, 1, &d), None).actions;
        let diff = max_abs_diff(&before, &after);
        if first_only {
            assert_eq!(
                diff, 0.0,
                "the last layer reached the output with first_only"
            );
        } else {
            assert!(
                diff > 1e-4,
                "the last layer did not reach the output: {diff}"
            );
        }
    }
}

#[test]
fn inference_is_deterministic_in_valid_mode_and_training_mode_is_not() {
    let ad = Device::flex().autodiff();
    let mut cfg = ActConfig::tiny();
    cfg.dropout = 0.3;
    let act = cfg.init(&ad);
    // Training mode on the autodiff device: dropout is active, two passes differ.
    let a = act.forward(input(&cfg, 2, 1, &ad), None).actions;
    let b = act.forward(input(&cfg, 2, 1, &ad), None).actions;
    assert!(
        max_abs_diff(&a, &b) > 1e-5,
        "dropout inactive in training mode"
    );

    // `valid()`: the model on the inner device with training flags off; z = 0.
    let inner = ad.clone().inner();
    let v = act.valid();
    let a = v.forward(input(&cfg, 2, 1, &inner), None);
    let b = v.forward(input(&cfg, 2, 1, &inner), None);
    assert!(a.mu.is_none());
    assert_eq!(to_vec(&a.actions), to_vec(&b.actions));
    // And it is the network the training model holds, not a fresh one.
    assert_eq!(parameter_count(&v), parameter_count(&act));
}

#[test]
fn parameter_count_of_the_tiny_model_matches_its_layers() {
    let cfg = ActConfig::tiny();
    let act = cfg.init(&dev());
    let h = cfg.hidden_dim;
    let lin = |i: usize, o: usize| i * o + o;
    let ln = 2 * h;
    let mha = 4 * lin(h, h);
    let ffn = lin(h, cfg.ffn_dim) + lin(cfg.ffn_dim, h);
    let enc_layer = mha + ffn + 2 * ln;
    let dec_layer = 2 * mha + ffn + 3 * ln;
    let r = &cfg.camera_backbone;
    // Tiny ResNet (widths 4, 8, 8, 16): convolutions, batch norm 4 values per channel.
    let bn = |c: usize| 4 * c;
    let block = |cin: usize, c: usize, ds: bool| {
        cin * c * 9 + c * c * 9 + 2 * bn(c) + if ds { cin * c + bn(c) } else { 0 }
    };
    let [w1, w2, w3, w4] = r.widths;
    let resnet = 3 * w1 * 49
        + bn(w1)
        + 2 * block(w1, w1, false)
        + block(w1, w2, true)
        + block(w2, w2, false)
        + block(w2, w3, true)
        + block(w3, w3, false)
        + block(w3, w4, true)
        + block(w4, w4, false);
    let want = resnet
        + (w4 * h + h) // input_proj
        + h + lin(cfg.state_dim, h) + lin(cfg.action_dim, h) // CVAE cls, joint, action
        + cfg.cvae_enc_layers * enc_layer
        + lin(h, 2 * cfg.latent_dim)
        + cfg.enc_layers * enc_layer
        + cfg.dec_layers * dec_layer
        + ln // decoder norm
        + lin(cfg.state_dim, h)
        + lin(cfg.latent_dim, h)
        + 2 * h // additional_pos_embed
        + cfg.chunk * h // query_embed
        + lin(h, cfg.action_dim);
    assert_eq!(parameter_count(&act), want);
}

/// The paper configuration's size, as docs/act.md reports it: 83,911,048 values, of which
/// 19,200 sit in the frozen batch norm (9,600 scale/shift, 9,600 running statistics).
#[test]
fn parameter_count_of_the_paper_model() {
    let act = ActConfig::paper().init(&dev());
    assert_eq!(parameter_count(&act), 83_911_048);
    assert_eq!(batch_norm_parameter_count(&act), 19_200);
}
