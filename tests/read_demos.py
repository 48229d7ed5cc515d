"""Reads tactx demonstrations with safetensors.numpy and json alone (the README's snippet)."""
import json
import sys
from pathlib import Path

import numpy as np
from safetensors.numpy import load_file

root = Path(sys.argv[1])
manifest = json.loads((root / "demos.json").read_text())
steps = 0
for e in manifest["episodes"]:
    ep = load_file(root / e["file"])
    n = e["steps"]
    assert ep["state"].shape == (n, 128) and ep["action"].shape == (n, 128), e
    assert np.all(ep["state"][:, 8:] == 0) and np.all(ep["action"][:, 8:] == 0)
    assert ep["contact"].shape == (n, 2) and ep["time"].shape == (n,)
    assert bool(ep["success"][0]) == e["success"], e
    for side in ("left", "right"):
        for sensor in manifest["sensors"]:
            key = {"daimon": "daimon.image", "eflesh": "eflesh.field",
                   "flexitac": "flexitac.pressure"}[sensor]
            assert ep[f"{side}.{key}"].shape[0] == n, (side, sensor)
    for cam in manifest["cameras"]:
        img = ep[f"images.{cam['name']}"]
        assert img.dtype == np.uint8 and img.shape == (n, cam["height"], cam["width"], 3)
    steps += n
print(f"{len(manifest['episodes'])} episodes, {steps} steps")
