"""Reads a tactx dataset with safetensors.numpy and json alone (the README's snippet)."""
import json
import sys
from pathlib import Path

import numpy as np
from safetensors.numpy import load_file

root = Path(sys.argv[1])
manifest = json.loads((root / "manifest.json").read_text())
frames = 0
for t in manifest["trajectories"]:
    shard = load_file(root / t["shard"])
    frames += len(t["time"])
    for side in ("left", "right"):
        sensor = t[side]
        if sensor == "daimon":
            q = shard[f"{side}.daimon.image"]                  # int8 (N, 224, 224, 3)
            scale = shard[f"{side}.daimon.scale"]              # float32 (N, 3), mm per step
            image = q.astype(np.float32) * scale[:, None, None, :]
            depth_gate = np.abs(image[..., 0]).mean(axis=(1, 2)) > 0.003
            assert image.shape == (len(t["time"]), 224, 224, 3)
            shape = image.shape
        elif sensor == "eflesh":
            field = shard[f"{side}.eflesh.field"]              # float32 (N, 15), uT
            assert field.shape == (len(t["time"]), 15)
        else:
            grid = shard[f"{side}.flexitac.pressure"]          # float32 (N, 12, 16) in [0, 1]
            assert grid.shape == (len(t["time"]), 12, 16)
    assert list(shard["contact"]) == t["contact"]
print("frames", frames)
print("daimon", shape)
