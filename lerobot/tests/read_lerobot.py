"""Checks a LeRobot v3.0 export with pyarrow, numpy and json alone.

Usage: python3 read_lerobot.py DIR

Reads every parquet file and JSON of DIR and checks: info.json's counts, features against the
data file's columns and arrow types (the types `datasets` gives LeRobot's features), every
column's shape, index continuity (index 0..N, frame_index restarting per episode,
episode_index), timestamps on the fps grid, the episodes' row ranges and per-episode stats,
the tasks file's pandas index, and meta/stats.json recomputed from the data as LeRobot's
compute_stats.py defines it. Prints "ok" and exits 0, or names the first failure and exits 1.
"""

import json
import struct
import sys
import zlib
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

QUANTILES = [(0.01, "q01"), (0.10, "q10"), (0.50, "q50"), (0.90, "q90"), (0.99, "q99")]


def fail(msg):
    print(f"FAIL: {msg}")
    sys.exit(1)


def check(cond, msg):
    if not cond:
        fail(msg)


def decode_png(data):
    """An 8-bit RGB PNG as an [H, W, 3] uint8 array (zlib and the five row filters)."""
    check(data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG")
    pos, idat = 8, b""
    w = h = None
    while pos < len(data):
        (n,) = struct.unpack(">I", data[pos : pos + 4])
        kind, body = data[pos + 4 : pos + 8], data[pos + 8 : pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, colour = struct.unpack(">IIBB", body[:10])
            check((depth, colour) == (8, 2), f"PNG is not 8-bit RGB: {depth}, {colour}")
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    raw = zlib.decompress(idat)
    stride = w * 3
    out = np.zeros((h, stride), dtype=np.int32)
    prev = np.zeros(stride, dtype=np.int32)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = np.frombuffer(raw, np.uint8, stride, y * (stride + 1) + 1).astype(np.int32)
        cur = np.zeros(stride, dtype=np.int32)
        for x in range(stride):
            a = cur[x - 3] if x >= 3 else 0
            b = prev[x]
            c = prev[x - 3] if x >= 3 else 0
            if f == 0:
                p = 0
            elif f == 1:
                p = a
            elif f == 2:
                p = b
            elif f == 3:
                p = (a + b) // 2
            else:
                pa_, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                p = a if pa_ <= pb and pa_ <= pc else (b if pb <= pc else c)
            cur[x] = (line[x] + p) & 0xFF
        out[y], prev = cur, cur
    return out.reshape(h, w, 3).astype(np.uint8)


def arrow_type(ft):
    """The arrow type `datasets` stores a LeRobot feature as."""
    if ft["dtype"] == "image":
        return pa.struct([("bytes", pa.binary()), ("path", pa.string())])
    base = {"float32": pa.float32(), "int64": pa.int64()}[ft["dtype"]]
    shape = ft["shape"]
    if shape == [1]:
        return base
    if len(shape) == 1:
        return pa.list_(base, shape[0])
    for _ in shape:
        base = pa.list_(base)
    return base


def column_array(table, key, ft):
    """A column as [T, *shape] (images decoded)."""
    col = table.column(key).combine_chunks()
    if ft["dtype"] == "image":
        frames = [decode_png(v["bytes"]) for v in col.to_pylist()]
        paths = [v["path"] for v in col.to_pylist()]
        return np.stack(frames), paths
    arr = np.array(col.to_pylist(), dtype=np.float64 if ft["dtype"] == "float32" else np.int64)
    check(arr.shape[1:] == tuple(ft["shape"]) or ft["shape"] == [1], f"{key}: shape {arr.shape}")
    return arr, None


def lerobot_stats(x, image):
    """One episode's stats as compute_stats.py: reduce over all but the last axis."""
    if image:
        x = x.astype(np.float64) / 255.0
    flat = x.reshape(-1, 1) if x.ndim == 1 else x.reshape(-1, x.shape[-1])
    s = {
        "min": flat.min(0),
        "max": flat.max(0),
        "mean": flat.mean(0),
        "std": flat.std(0),
        "count": np.array([len(x)]),
    }
    for q, name in QUANTILES:
        s[name] = np.quantile(flat, q, axis=0)
    if image:
        s = {k: v if k == "count" else v.reshape(3, 1, 1) for k, v in s.items()}
    return s


def close(a, b, what, tol=1e-5):
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    check(a.shape == b.shape, f"{what}: shape {a.shape}, expected {b.shape}")
    check(np.allclose(a, b, rtol=tol, atol=tol), f"{what}: {a.ravel()[:6]} vs {b.ravel()[:6]}")


def main(root):
    info = json.loads((root / "meta/info.json").read_text())
    check(info["codebase_version"] == "v3.0", "codebase_version")
    for key in ["fps", "total_episodes", "total_frames", "total_tasks", "chunks_size",
                "data_path", "video_path", "robot_type", "features", "splits"]:
        check(key in info, f"info.json has no {key}")
    check(info["data_path"] == "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet",
          "data_path")
    feats, fps = info["features"], info["fps"]

    data_file = root / info["data_path"].format(chunk_index=0, file_index=0)
    pf = pq.ParquetFile(data_file)
    data = pf.read()
    n = data.num_rows
    check(n == info["total_frames"], f"{n} rows, total_frames {info['total_frames']}")
    check(set(data.column_names) == set(feats), f"columns {data.column_names} vs features")
    for key, ft in feats.items():
        got = data.schema.field(key).type
        check(got.equals(arrow_type(ft)), f"{key}: arrow type {got}, expected {arrow_type(ft)}")
        check("names" in ft and "shape" in ft, f"{key}: no names or shape")
        if ft["dtype"] == "image":
            check(ft["names"] == ["height", "width", "channels"], f"{key}: names")

    cols = {k: column_array(data, k, ft) for k, ft in feats.items()}
    index = cols["index"][0]
    ep = cols["episode_index"][0]
    fi = cols["frame_index"][0]
    check((index == np.arange(n)).all(), "index is not 0..N")
    n_eps = info["total_episodes"]
    check(pf.num_row_groups == n_eps, f"{pf.num_row_groups} row groups, {n_eps} episodes")
    check((np.diff(ep) >= 0).all() and set(ep.tolist()) == set(range(n_eps)), "episode_index")
    starts = [int(np.argmax(ep == e)) for e in range(n_eps)]
    for e in range(n_eps):
        rows = np.nonzero(ep == e)[0]
        check((fi[rows] == np.arange(len(rows))).all(), f"frame_index of episode {e}")
        ts = cols["timestamp"][0][rows]
        check(np.abs(ts - fi[rows] / fps).max() < 1e-4, f"timestamps of episode {e}")
    check((cols["task_index"][0] == 0).all(), "task_index")
    for key, ft in feats.items():
        if ft["dtype"] == "image":
            frames, paths = cols[key]
            check(frames.shape[1:] == tuple(ft["shape"]), f"{key}: frames {frames.shape}")
            check(paths == [f"frame-{k:06d}.png" for k in fi], f"{key}: paths")

    eps = pq.read_table(root / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    check(len(eps) == n_eps, "episodes rows")
    tasks = pq.read_table(root / "meta/tasks.parquet")
    check(tasks.column("task_index").to_pylist() == [0], "tasks.parquet task_index")
    task = tasks.column("task").to_pylist()[0]
    pandas_meta = json.loads(tasks.schema.metadata[b"pandas"])
    check(pandas_meta["index_columns"] == ["task"], "tasks.parquet: task is not the index")
    try:
        import pandas

        df = pandas.read_parquet(root / "meta/tasks.parquet")
        check(df.iloc[0].name == task and int(df.loc[task].task_index) == 0, "pandas tasks")
    except ImportError:
        pass

    per_episode = []
    for e, row in enumerate(eps):
        rows = np.nonzero(ep == e)[0]
        for key, want in [("episode_index", e), ("length", len(rows)),
                          ("dataset_from_index", starts[e]),
                          ("dataset_to_index", starts[e] + len(rows)),
                          ("data/chunk_index", 0), ("data/file_index", 0),
                          ("meta/episodes/chunk_index", 0), ("meta/episodes/file_index", 0),
                          ("tasks", [task])]:
            check(row.get(key) == want, f"episode {e}: {key} = {row.get(key)}, expected {want}")
        stats = {}
        for key, ft in feats.items():
            s = lerobot_stats(cols[key][0][rows], ft["dtype"] == "image")
            for name, v in s.items():
                close(row[f"stats/{key}/{name}"], v, f"episode {e} stats/{key}/{name}")
            stats[key] = s
        per_episode.append(stats)

    stats = json.loads((root / "meta/stats.json").read_text())
    check(set(stats) == set(feats), "stats.json keys")
    for key, ft in feats.items():
        image = ft["dtype"] == "image"
        whole = lerobot_stats(cols[key][0], image)
        for name in ["min", "max", "mean", "std", "count"]:
            close(stats[key][name], whole[name], f"stats.json {key}/{name}")
        for q, name in QUANTILES:
            each = np.stack([s[key][name] for s in per_episode])
            want = each.min(0) if q <= 0.5 else each.max(0)
            close(stats[key][name], want, f"stats.json {key}/{name}")
    print("ok")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        fail("usage: read_lerobot.py DIR")
    main(Path(sys.argv[1]))
