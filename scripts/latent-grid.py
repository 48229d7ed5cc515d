#!/usr/bin/env python3
"""What limits the latent: one TactX training per (setting, seed) on one dataset, varying one
thing at a time from a preset, each evaluated; prints the grid as a Markdown table.

    scripts/latent-grid.py --config experiments/ci.toml --dataset out/reproduce/dataset \
        --out out/grid-ci --seeds 42,1,2 [--settings preset,kl_mean,lr_1e-3,...]

Each setting is the preset with a few fields changed (see SETTINGS). Finished runs and
evaluations are reused, so an interrupted grid resumes. Python's standard library only.
"""

import argparse
import json
import math
import subprocess
import sys
import tomllib
from pathlib import Path


def scale_length(k):
    """Training k times as long, the warm-ups the same share of it."""

    def apply(p):
        t = p["train"]
        t["epochs"] = t["epochs"] * k
        loss = t.setdefault("loss", {})
        for w in ("beta_warmup_epochs", "alpha_warmup_epochs"):
            loss[w] = loss.get(w, 30.0) * k
        t["checkpoint_every"] = t.get("checkpoint_every", 10) * k

    return apply


def set_fields(**fields):
    def apply(p):
        for path, v in fields.items():
            d = p
            *parents, leaf = path.split("__")
            for k in parents:
                d = d.setdefault(k, {})
            d[leaf] = v

    return apply


SETTINGS = {
    "preset": [],
    "kl_mean": [set_fields(train__loss__kl_reduction="mean")],
    "lr_1e-3": [set_fields(train__learning_rate=1e-3)],
    "lr_1e-3+kl_mean": [
        set_fields(train__learning_rate=1e-3, train__loss__kl_reduction="mean")
    ],
    "kl_sum": [set_fields(train__loss__kl_reduction="sum")],
    "lr_1e-4": [set_fields(train__learning_rate=1e-4)],
    "lr_1e-4+kl_sum": [
        set_fields(train__learning_rate=1e-4, train__loss__kl_reduction="sum")
    ],
    "5x_length": [scale_length(5)],
    "5x_length+kl_mean": [scale_length(5), set_fields(train__loss__kl_reduction="mean")],
    "5x_length+kl_sum": [scale_length(5), set_fields(train__loss__kl_reduction="sum")],
}


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {v!r} as TOML")


def toml_dump(d, prefix=""):
    lines, tables = [], []
    for k, v in d.items():
        if isinstance(v, dict):
            tables.append((k, v))
        else:
            lines.append(f"{k} = {toml_value(v)}")
    out = []
    if prefix and lines:
        out.append(f"[{prefix}]")
    out.extend(lines)
    for k, v in tables:
        name = f"{prefix}.{k}" if prefix else k
        sub = toml_dump(v, name)
        if sub:
            out.append("")
            out.append(sub)
    return "\n".join(out)


def run(cmd):
    print("+", " ".join(map(str, cmd)), flush=True)
    subprocess.run(list(map(str, cmd)), check=True)


def last_epoch(run_dir):
    lines = (run_dir / "metrics.jsonl").read_text().splitlines()
    return json.loads(lines[-1])


def fmt(values, spec="{:.3f}", scale=1.0):
    v = [x * scale for x in values if x is not None and math.isfinite(x)]
    if not v:
        return "—"
    m = sum(v) / len(v)
    if len(v) == 1:
        return spec.format(m)
    sd = math.sqrt(sum((x - m) ** 2 for x in v) / len(v))
    return f"{spec.format(m)} ± {spec.format(sd)}"


SENSORS = ["daimon", "eflesh", "flexitac"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", type=Path, required=True)
    ap.add_argument("--dataset", type=Path, required=True)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--seeds", default="42,1,2")
    ap.add_argument("--settings", default="preset,kl_mean,lr_1e-3,lr_1e-3+kl_mean")
    ap.add_argument("--tactx", default="target/release/tactx")
    ap.add_argument("--table-only", action="store_true", help="only print the table")
    a = ap.parse_args()
    base = tomllib.loads(a.config.read_text())
    seeds = [int(s) for s in a.seeds.split(",")]
    settings = a.settings.split(",")
    for s in settings:
        if s not in SETTINGS:
            sys.exit(f"unknown setting `{s}`; known: {', '.join(SETTINGS)}")
    a.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for s in settings:
        per_seed = []
        for seed in seeds:
            preset = json.loads(json.dumps(base))
            for f in SETTINGS[s]:
                f(preset)
            preset["train"]["seed"] = seed
            cfg = a.out / f"{s}-seed{seed}.toml"
            cfg.write_text(f"# {s}, seed {seed}: written by scripts/latent-grid.py from "
                           f"{a.config}\n" + toml_dump(preset) + "\n")
            run_dir = a.out / f"{s}-seed{seed}"
            if not a.table_only:
                if not (run_dir / "encoders" / "flexitac.safetensors").exists():
                    resume = ["--resume"] if (run_dir / "run.json").exists() else []
                    run([a.tactx, "train", "--config", cfg, "--dataset", a.dataset,
                         "--out", run_dir, *resume])
                if not (run_dir / "eval" / "evaluation.json").exists():
                    run([a.tactx, "evaluate", "--run", run_dir, "--config", cfg])
            if (run_dir / "eval" / "evaluation.json").exists():
                ev = json.loads((run_dir / "eval" / "evaluation.json").read_text())
                per_seed.append((last_epoch(run_dir), ev))
        rows.append((s, per_seed))

    print(f"\n{len(seeds)} seeds ({a.seeds}), dataset {a.dataset}, preset {a.config}; "
          "per-sensor numbers are tactx evaluate's, on validation contacts\n")
    print("| setting | KL D / E / F (nats) | active units D / E / F | self-recon of g(mu) "
          "D / E / F | training-mean predictor D / E / F | training-median predictor "
          "D / E / F | sensor probe | objects self / cross | pair cosine "
          "| D-F cosine through E |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for s, per in rows:
        if not per:
            print(f"| {s} | (not run) |")
            continue

        def lat(key, spec):
            out = []
            for k in SENSORS:
                vals = []
                for _, ev in per:
                    d = (ev["trained"].get("latent") or {}).get(k)
                    vals.append(d.get(key) if d else None)
                out.append(fmt(vals, spec))
            return " / ".join(out)

        tr = [p[1]["trained"] for p in per]
        probe = fmt([t["sensor_probe"]["accuracy"] if t.get("sensor_probe") else None
                     for t in tr], "{:.1f}", 100)
        obj = (fmt([t["objects"]["mean_self"] for t in tr], "{:.1f}", 100) + " / " +
               fmt([t["objects"]["mean_cross"] for t in tr], "{:.1f}", 100))
        pc = fmt([sum(c["mean"] for c in t["pair_cosine"].values()) / 3 for t in tr])
        df = fmt([t["transitive"]["mean"] for t in tr])
        print(f"| {s} | {lat('kl', '{:.2f}')} | {lat('active_units', '{:.1f}')} "
              f"| {lat('recon_self', '{:.3f}')} | {lat('recon_mean_predictor', '{:.3f}')} "
              f"| {lat('recon_median_predictor', '{:.3f}')} | {probe} % | {obj} % | {pc} "
              f"| {df} |")


if __name__ == "__main__":
    main()
