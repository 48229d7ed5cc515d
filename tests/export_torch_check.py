"""Checks a `tactx export-torch` folder against `tactx encode`'s latents, end to end.

    python3 export_torch_check.py EXPORT RUN DATASET LATENTS [--torch MODULE_DIR]

Every row of LATENTS (every frame of DATASET, both fingers) is rebuilt from the dataset's
raw values: the shard's observation, the right finger's turned by the load-time rotation,
normalized as EXPORT/<sensor>.json says, and encoded from EXPORT/<sensor>.safetensors by
an encoder written here in numpy from the PyTorch-named tensors alone (conv by im2col,
batch norm in eval mode from the running statistics, max and average pooling, Linear
weights [out, in]). Its mu must match tactx's to 1e-4 relative. With --torch the same rows
go through MODULE_DIR/tactx_torch.py instead (needs torch). The numpy path imports numpy
and safetensors.numpy only.
"""

import contextlib
import hashlib
import json
import sys
from pathlib import Path

import numpy as np
from numpy.lib.stride_tricks import sliding_window_view
from safetensors import safe_open
from safetensors.numpy import load_file

FORMAT = "tactx-torch/1"
SENSORS = ["daimon", "eflesh", "flexitac"]


def conv(x, w, stride, pad):
    x = np.pad(x, ((0, 0), (0, 0), (pad, pad), (pad, pad)))
    k = w.shape[2]
    cols = sliding_window_view(x, (k, k), axis=(2, 3))[:, :, ::stride, ::stride]
    return np.einsum("nchwij,ocij->nohw", cols, w, optimize=True)


def batch_norm(x, s, p, eps):
    shape = (1, -1) + (1,) * (x.ndim - 2)
    mean, var = s[f"{p}.running_mean"].reshape(shape), s[f"{p}.running_var"].reshape(shape)
    return (x - mean) / np.sqrt(var + eps) * s[f"{p}.weight"].reshape(shape) + s[f"{p}.bias"].reshape(shape)


def max_pool(x, k, stride, pad):
    x = np.pad(x, ((0, 0), (0, 0), (pad, pad), (pad, pad)), constant_values=-np.inf)
    return sliding_window_view(x, (k, k), axis=(2, 3))[:, :, ::stride, ::stride].max(axis=(4, 5))


def linear(x, s, p):
    return x @ s[f"{p}.weight"].T + s[f"{p}.bias"]


def relu(x):
    return np.maximum(x, 0.0)


def block(x, s, p, stride, eps):
    y = relu(batch_norm(conv(x, s[f"{p}.conv1.weight"], stride, 1), s, f"{p}.bn1", eps))
    y = batch_norm(conv(y, s[f"{p}.conv2.weight"], 1, 1), s, f"{p}.bn2", eps)
    if f"{p}.downsample.conv.weight" in s:
        x = batch_norm(conv(x, s[f"{p}.downsample.conv.weight"], stride, 0), s, f"{p}.downsample.bn", eps)
    return relu(y + x)


def forward(cfg, s, x):
    """mu of normalized inputs x, in float64."""
    m, eps = cfg["model"], cfg["batch_norm"]["eps"]
    sensor = cfg["sensor"]
    if sensor == "daimon":
        y = relu(batch_norm(conv(x, s["backbone.stem.weight"], 2, 3), s, "backbone.stem_bn", eps))
        y = max_pool(y, 3, 2, 1)
        k = 0
        for stage, (w, n) in enumerate(zip(m["daimon_widths"], m["daimon_blocks"])):
            for b in range(n):
                y = block(y, s, f"backbone.blocks.{k}", 2 if stage > 0 and b == 0 else 1, eps)
                k += 1
        f = y.mean(axis=(2, 3))
        if "backbone.proj.weight" in s:
            f = relu(linear(f, s, "backbone.proj"))
    elif sensor == "eflesh":
        f = x.reshape(len(x), -1)
        for k in range(len(m["eflesh_hidden"]) + 1):
            f = relu(linear(f, s, f"backbone.layers.{k}"))
    else:
        y = relu(batch_norm(conv(x, s["backbone.stem.weight"], 1, 1), s, "backbone.stem_bn", eps))
        for k in range(len(m["flexitac_widths"])):
            y = block(y, s, f"backbone.blocks.{k}", 1 if k == 0 else 2, eps)
        f = relu(linear(y.mean(axis=(2, 3)), s, "backbone.proj"))
    out = linear(relu(linear(f, s, "head.fc1")), s, "head.fc2")
    d = m["latent_dim"]
    assert out.shape[1] == 2 * d, out.shape
    return out[:, :d]


def normalize(spec, raw):
    """The export's normalization, written from its json alone."""
    x = raw.astype(np.float64)
    if x.ndim == 4:  # Daimon (N, H, W, 3): area average, channels first
        a = spec["area_average"]
        n, h, w, c = x.shape
        x = x.reshape(n, h // a, a, w // a, a, c).mean(axis=(2, 4)).transpose(0, 3, 1, 2)
    x = x.reshape(len(x), *spec["shape"])
    shape = (1, -1) + (1,) * (x.ndim - 2)
    return (x - np.array(spec["mean"]).reshape(shape)) / np.array(spec["std"]).reshape(shape)


def rotate(sensor, raw, partner):
    """The dataset's load-time rotation of the right finger (dataset/src/pairing.rs)."""
    if sensor == "daimon":
        out = raw[:, :, ::-1, :].copy()
        out[..., 1] *= -1
        return out
    if sensor == "flexitac":
        return raw[:, :, ::-1].copy()
    out = np.empty_like(raw)
    for i, p in enumerate(partner):
        out[:, 3 * p] = -raw[:, 3 * i]
        out[:, 3 * p + 1 : 3 * p + 3] = raw[:, 3 * i + 1 : 3 * i + 3]
    return out


def raw_rows(dataset, lat):
    """Raw observation of every latents row, per sensor, with the rows' indices."""
    manifest = json.loads((dataset / "manifest.json").read_text())
    mags = manifest["eflesh_magnetometers"]
    mirror = lambda x, y: next(j for j, (u, v) in enumerate(mags) if abs(u + x) < 1e-6 and abs(v - y) < 1e-6)
    partner = [mirror(x, y) for x, y in mags]
    by_id = {t["id"]: t for t in manifest["trajectories"]}
    parts = {s: ([], []) for s in SENSORS}
    for tid in np.unique(lat["trajectory"]):
        t = by_id[int(tid)]
        shard = load_file(dataset / t["shard"])
        for side_code, side in enumerate(["left", "right"]):
            sensor = t[side]
            rows = np.nonzero((lat["trajectory"] == tid) & (lat["side"] == side_code))[0]
            assert (lat["sensor"][rows] == SENSORS.index(sensor)).all()
            frames = lat["frame"][rows].astype(np.int64)
            if sensor == "daimon":
                q = shard[f"{side}.daimon.image"][frames]
                raw = q.astype(np.float32) * shard[f"{side}.daimon.scale"][frames][:, None, None, :]
            elif sensor == "eflesh":
                raw = shard[f"{side}.eflesh.field"][frames]
            else:
                raw = shard[f"{side}.flexitac.pressure"][frames]
            if side == "right":
                raw = rotate(sensor, raw, partner)
            parts[sensor][0].append(rows)
            parts[sensor][1].append(raw)
    return {s: (np.concatenate(r), np.concatenate(v)) for s, (r, v) in parts.items() if r}


def sha256(path):
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def check_files(export, run):
    manifest = json.loads((export / "manifest.json").read_text())
    assert manifest["format"] == FORMAT, manifest["format"]
    assert [e["sensor"] for e in manifest["sensors"]] == SENSORS, manifest["sensors"]
    cfgs, states = {}, {}
    for e in manifest["sensors"]:
        sensor = e["sensor"]
        cfg = json.loads((export / e["config"]).read_text())
        assert cfg["format"] == FORMAT and cfg["sensor"] == sensor
        assert cfg["weights_sha256"] == e["weights_sha256"] == sha256(export / cfg["weights"])
        src = cfg["source"]
        assert src["encoder_sha256"] == sha256(run / src["encoder"]), sensor
        assert Path(src["run"]).resolve() == run.resolve(), src["run"]
        assert cfg["batch_norm"] == {"eps": 1e-5, "momentum": 0.1}, cfg["batch_norm"]
        with safe_open(run / src["encoder"], "np") as f:
            space = f.metadata().get("tactx.latent_space")
        assert space is not None and cfg["latent_space"] == manifest["latent_space"] == space, (sensor, cfg["latent_space"], space)
        with safe_open(export / cfg["weights"], "np") as f:
            assert json.loads(f.metadata()["tactx"]) == {"format": FORMAT, "sensor": sensor}
        s = load_file(export / cfg["weights"])
        for k, v in s.items():
            for word in ("gamma", "beta", "Daimon", "EFlesh", "FlexiTac"):
                assert word not in k, f"{sensor}: burn name in key {k}"
            if k.endswith("num_batches_tracked"):
                assert v.dtype == np.int64 and v.shape == (), (k, v.dtype, v.shape)
            else:
                assert v.dtype == np.float32, (k, v.dtype)
        assert e["tensors"] == len(s)
        cfgs[sensor], states[sensor] = cfg, s
    return cfgs, states


class Used(dict):
    """A state dict that records which keys the forward read."""

    def __init__(self, d):
        super().__init__({k: v.astype(np.float64) for k, v in d.items()})
        self.read = set()

    def __getitem__(self, k):
        self.read.add(k)
        return super().__getitem__(k)


def main():
    args = sys.argv[1:]
    torch_dir = None
    if "--torch" in args:
        i = args.index("--torch")
        torch_dir = args[i + 1]
        del args[i : i + 2]
    export, run, dataset, latents = map(Path, args)
    cfgs, states = check_files(export, run)
    lat = load_file(latents)
    mu = lat["mu"].astype(np.float64)
    if torch_dir is not None:
        sys.path.insert(0, torch_dir)
        sys.dont_write_bytecode = True  # no __pycache__ left in the source tree
        import torch
        from tactx_torch import TactxEncoder
    for sensor, (rows, raw) in raw_rows(dataset, lat).items():
        cfg, want = cfgs[sensor], mu[rows]
        if torch_dir is None:
            s = Used(states[sensor])
            encode = lambda r: forward(cfg, s, normalize(cfg["input"], r))
        else:
            enc = TactxEncoder.from_export(export, sensor)
            encode = lambda r: enc(enc.normalize(r))[0].double().numpy()
        with torch.no_grad() if torch_dir else contextlib.nullcontext():
            got = np.concatenate([encode(raw[k : k + 128]) for k in range(0, len(raw), 128)])
        if torch_dir is None:
            unused = {k for k in s if not k.endswith("num_batches_tracked")} - s.read
            assert not unused, f"{sensor}: tensors the forward never read: {sorted(unused)}"
        err = np.abs(got - want).max() / max(np.abs(want).max(), 1e-6)
        print(f"{sensor}: {len(rows)} rows, max |mu - tactx| / max |tactx| = {err:.2e}")
        assert err < 1e-4, f"{sensor}: mu differs from tactx encode by {err:.2e} (relative)"
    print("ok", "torch" if torch_dir else "numpy")


if __name__ == "__main__":
    main()
