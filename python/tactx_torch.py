"""TactX encoders in PyTorch, loaded from a `tactx export-torch` folder.

    enc = TactxEncoder.from_export("export", "flexitac")       # eval mode, strict load
    mu, log_var = enc(enc.normalize(pressure))                  # pressure: (N, 12, 16)

The modules mirror src/train/model.rs layer for layer (and so the `state_dict` keys of the
exported files): the Daimon ResNet, the eFlesh MLP and the FlexiTac residual CNN, each
followed by the projection head Linear(feature, feature) - ReLU - Linear(feature, 2 d).
`normalize` applies the input normalization of DIR/<sensor>.json exactly as tactx does.
Needs torch and safetensors only. See docs/export-torch.md.
"""

import json
from pathlib import Path

import torch
from torch import nn
import torch.nn.functional as F
from safetensors.torch import load_file

FORMAT = "tactx-torch/1"
EFLESH_CHANNELS = 15


def _bn(c, bn):
    return nn.BatchNorm2d(c, eps=bn["eps"], momentum=bn["momentum"])


def _conv(cin, cout, k, stride, pad):
    return nn.Conv2d(cin, cout, k, stride=stride, padding=pad, bias=False)


class Downsample(nn.Module):
    """1x1 projection shortcut: conv, batch norm."""

    def __init__(self, cin, cout, stride, bn):
        super().__init__()
        self.conv = _conv(cin, cout, 1, stride, 0)
        self.bn = _bn(cout, bn)

    def forward(self, x):
        return self.bn(self.conv(x))


class BasicBlock(nn.Module):
    """Two 3x3 convolutions with batch norm; identity or 1x1 projection shortcut."""

    def __init__(self, cin, cout, stride, bn):
        super().__init__()
        self.conv1 = _conv(cin, cout, 3, stride, 1)
        self.bn1 = _bn(cout, bn)
        self.conv2 = _conv(cout, cout, 3, 1, 1)
        self.bn2 = _bn(cout, bn)
        self.downsample = Downsample(cin, cout, stride, bn) if stride != 1 or cin != cout else None

    def forward(self, x):
        y = F.relu(self.bn1(self.conv1(x)))
        y = self.bn2(self.conv2(y))
        shortcut = x if self.downsample is None else self.downsample(x)
        return F.relu(y + shortcut)


class ResNet(nn.Module):
    """Daimon: 7x7/2 stem, BN, ReLU, 3x3/2 max pool (padding 1), basic blocks (the first of
    every stage after the first at stride 2), global average pool, and a Linear + ReLU to
    the feature only when the last width is not the feature width."""

    def __init__(self, m, bn):
        super().__init__()
        stem = m["daimon_stem"]
        self.stem = _conv(3, stem, 7, 2, 3)
        self.stem_bn = _bn(stem, bn)
        self.pool = nn.MaxPool2d(3, stride=2, padding=1)
        blocks, cin = [], stem
        for s, (w, n) in enumerate(zip(m["daimon_widths"], m["daimon_blocks"])):
            for b in range(n):
                blocks.append(BasicBlock(cin, w, 2 if s > 0 and b == 0 else 1, bn))
                cin = w
        self.blocks = nn.ModuleList(blocks)
        self.proj = nn.Linear(cin, m["feature_dim"]) if cin != m["feature_dim"] else None

    def forward(self, x):
        y = self.pool(F.relu(self.stem_bn(self.stem(x))))
        for b in self.blocks:
            y = b(y)
        f = y.mean(dim=(2, 3))
        return f if self.proj is None else F.relu(self.proj(f))


class Mlp(nn.Module):
    """eFlesh: Linear layers, a ReLU after every one (burn's Mlp puts one between layers and
    its backbone one after the last)."""

    def __init__(self, m):
        super().__init__()
        dims = [EFLESH_CHANNELS, *m["eflesh_hidden"], m["feature_dim"]]
        self.layers = nn.ModuleList(nn.Linear(a, b) for a, b in zip(dims, dims[1:]))

    def forward(self, x):
        x = x.reshape(x.shape[0], -1)
        for layer in self.layers:
            x = F.relu(layer(x))
        return x


class ResidualCnn(nn.Module):
    """FlexiTac: 3x3 stem, BN, ReLU, one basic block per stage (stride 2 after the first),
    global average pool, Linear + ReLU to the feature."""

    def __init__(self, m, bn):
        super().__init__()
        widths = m["flexitac_widths"]
        self.stem = _conv(1, widths[0], 3, 1, 1)
        self.stem_bn = _bn(widths[0], bn)
        blocks, cin = [], widths[0]
        for s, w in enumerate(widths):
            blocks.append(BasicBlock(cin, w, 1 if s == 0 else 2, bn))
            cin = w
        self.blocks = nn.ModuleList(blocks)
        self.proj = nn.Linear(cin, m["feature_dim"])

    def forward(self, x):
        y = F.relu(self.stem_bn(self.stem(x)))
        for b in self.blocks:
            y = b(y)
        return F.relu(self.proj(y.mean(dim=(2, 3))))


class Head(nn.Module):
    """Projection head: Linear - ReLU - Linear to (mu, log_var)."""

    def __init__(self, feature, latent):
        super().__init__()
        self.fc1 = nn.Linear(feature, feature)
        self.fc2 = nn.Linear(feature, 2 * latent)
        self.latent_dim = latent

    def forward(self, f):
        out = self.fc2(F.relu(self.fc1(f)))
        return out[:, : self.latent_dim], out[:, self.latent_dim :]


class TactxEncoder(nn.Module):
    """One sensor's TactX encoder, built from the `<sensor>.json` of an export."""

    def __init__(self, config):
        super().__init__()
        if config.get("format") != FORMAT:
            raise ValueError(f"not a {FORMAT} config: format {config.get('format')!r}")
        self.config = config
        self.sensor = config["sensor"]
        m, bn = config["model"], config["batch_norm"]
        if self.sensor == "daimon":
            self.backbone = ResNet(m, bn)
        elif self.sensor == "eflesh":
            self.backbone = Mlp(m)
        elif self.sensor == "flexitac":
            self.backbone = ResidualCnn(m, bn)
        else:
            raise ValueError(f"unknown sensor {self.sensor!r}")
        self.head = Head(m["feature_dim"], m["latent_dim"])
        spec = config["input"]
        stat = (-1,) + (1,) * (len(spec["shape"]) - 1)
        self.register_buffer("input_mean", torch.tensor(spec["mean"]).reshape(stat), False)
        self.register_buffer("input_std", torch.tensor(spec["std"]).reshape(stat), False)

    @classmethod
    def from_export(cls, directory, sensor, map_location="cpu"):
        """The `sensor` encoder of an export folder, weights loaded strictly, in eval mode."""
        directory = Path(directory)
        config = json.loads((directory / f"{sensor}.json").read_text())
        enc = cls(config)
        state = load_file(directory / config["weights"], device=str(map_location))
        enc.load_state_dict(state, strict=True)
        return enc.to(map_location).eval()

    def normalize(self, raw):
        """Raw observations (N, *raw_shape), as the dataset stores them (the right finger's
        after the load-time rotation), to normalized inputs (N, *shape)."""
        spec = self.config["input"]
        x = torch.as_tensor(raw, dtype=torch.float32, device=self.input_mean.device)
        if tuple(x.shape[1:]) != tuple(spec["raw_shape"]):
            want = tuple(spec["raw_shape"])
            raise ValueError(f"{self.sensor}: raw shape {tuple(x.shape)}, expected (N, *{want})")
        if self.sensor == "daimon":
            x = x.permute(0, 3, 1, 2)  # channels first
            a = spec["area_average"]
            if a > 1:
                x = F.avg_pool2d(x, a)
        x = x.reshape(x.shape[0], *spec["shape"])
        return (x - self.input_mean) / self.input_std

    def forward(self, x):
        """Normalized inputs (N, *shape) to (mu, log_var), each (N, latent_dim)."""
        return self.head(self.backbone(x))
