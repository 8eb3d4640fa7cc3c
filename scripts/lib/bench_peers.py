"""Times Open3D's VoxelGrid.create_from_triangle_mesh_within_bounds on the cases map_builder_bench
exported (--export-mesh DIR): same triangles, same grid bounds and voxel size. Prints the ratio
Open3D time / map_builder fast time per case and writes DIR/peers.json.

Open3D releases before 0.19 test every voxel against every triangle (cost voxels x triangles): when
a full run would exceed the time budget, such a release is timed on evenly spread one-voxel-thick
x slabs of the same grid and extrapolated (labelled "sampled"). Later releases walk the triangles
and are always run whole.
"""

import argparse
import json
import os
import statistics
import sys
import time

import numpy as np
import open3d as o3d

TARGET_RATIO = 3.0
LONG_RUN_S = 10.0
SHORT_STAGE_S = 0.02  # shorter stages get more runs, up to MAX_SHORT_RUNS (as map_builder_bench)
MAX_SHORT_RUNS = 200


def read_ply(path):
    """The binary little-endian PLY map_builder_bench writes: double x y z, uchar-int faces."""
    with open(path, "rb") as f:
        header = []
        while True:
            line = f.readline()
            if not line:
                raise ValueError(f"{path}: no end_header")
            header.append(line.decode("ascii").strip())
            if header[-1] == "end_header":
                break
        data = f.read()
    if "format binary_little_endian 1.0" not in header:
        raise ValueError(f"{path}: not a binary little-endian PLY")
    vertices = faces = None
    for line in header:
        if line.startswith("element vertex "):
            vertices = int(line.split()[2])
        elif line.startswith("element face "):
            faces = int(line.split()[2])
    vertex_bytes = vertices * 3 * 8
    xyz = np.frombuffer(data, dtype="<f8", count=vertices * 3).reshape(-1, 3)
    face_type = np.dtype([("n", "u1"), ("i", "<i4", (3,))])
    face = np.frombuffer(data, dtype=face_type, count=faces, offset=vertex_bytes)
    if faces and not np.all(face["n"] == 3):
        raise ValueError(f"{path}: a face is not a triangle")
    return xyz.copy(), face["i"].astype(np.int32)


def voxelize(mesh, g, lo, hi):
    return o3d.geometry.VoxelGrid.create_from_triangle_mesh_within_bounds(mesh, g, lo, hi)


def timed(call):
    start = time.perf_counter()
    result = call()
    return time.perf_counter() - start, result


def measure(mesh, case, runs, budget_s):
    spec = case["spec"]
    g = spec["grid_size"]
    nx = spec["grid_number_x"]
    lo = np.array(case["min_bound"], dtype=float)
    hi = np.array(case["max_bound"], dtype=float)

    def slab(i):
        slab_lo = lo.copy()
        slab_lo[0] = lo[0] + i * g
        slab_hi = hi.copy()
        slab_hi[0] = slab_lo[0] + g
        return timed(lambda: voxelize(mesh, g, slab_lo, slab_hi))

    # Probe one slab to predict a full run. Releases that test every voxel of the bounds honour
    # max_bound and cost voxels x triangles; releases that walk the triangles (0.19 and later)
    # return voxels beyond max_bound and cost about as much on a slab as on the whole grid.
    probe_s, probe = slab(nx // 2)
    index = np.array([v.grid_index for v in probe.get_voxels()], dtype=np.int64).reshape(-1, 3)
    honours_bounds = not len(index) or bool(np.all(index[:, 0] == 0))
    predicted = probe_s * nx if honours_bounds else probe_s
    if predicted <= budget_s:
        seconds, grid = [], None
        # As map_builder_bench: runs of microseconds repeat until SHORT_STAGE_S have passed.
        r = 0
        while r < runs or (sum(seconds) < SHORT_STAGE_S and r < MAX_SHORT_RUNS):
            s, grid = timed(lambda: voxelize(mesh, g, lo, hi))
            seconds.append(s)
            r += 1
            if (r == 1 and s > LONG_RUN_S) or sum(seconds) > budget_s:
                break
        return {"mode": "full", "seconds": seconds, "median_s": statistics.median(seconds),
                "predicted_s": predicted, "honours_max_bound": honours_bounds}, grid
    count = max(3, min(nx, int(budget_s / max(probe_s, 1e-9))))
    columns = sorted({int(round(c)) for c in np.linspace(0, nx - 1, count)})
    total = sum(slab(i)[0] for i in columns)
    return {"mode": "sampled", "slabs": len(columns), "of_slabs": nx, "median_s": total * nx / len(columns),
            "predicted_s": predicted, "honours_max_bound": honours_bounds}, None


def agreement(grid, case, occupancy_path):
    """Cells Open3D and map_builder both mark, and those only one of them marks."""
    spec = case["spec"]
    nx, ny = spec["grid_number_x"], spec["grid_number_y"]
    ours = np.fromfile(occupancy_path, dtype=np.uint8) != 0
    theirs = np.zeros_like(ours)
    index = np.array([v.grid_index for v in grid.get_voxels()], dtype=np.int64).reshape(-1, 3)
    if len(index):
        inside = np.all(index >= 0, axis=1) & (index[:, 0] < nx) & (index[:, 1] < ny)
        linear = index[inside, 0] + nx * (index[inside, 1] + ny * index[inside, 2])
        linear = linear[linear < ours.size]
        theirs[linear] = True
    return {"both": int(np.sum(ours & theirs)), "open3d_only": int(np.sum(theirs & ~ours)),
            "map_builder_only": int(np.sum(ours & ~theirs))}


def fmt_s(s):
    if s is None or s <= 0:
        return "-"
    if s < 1e-3:
        return f"{s * 1e6:.1f} us"
    if s < 1:
        return f"{s * 1e3:.2f} ms"
    return f"{s:.2f} s"


def fmt_ratio(r):
    if not r:
        return "-"
    return f"{r:.0f}x" if r >= 100 else f"{r:.1f}x" if r >= 10 else f"{r:.2f}x"


def fmt_count(n):
    if n >= 1e9:
        return f"{n / 1e9:.2f}G"
    if n >= 1e6:
        return f"{n / 1e6:.1f}M"
    if n >= 1e4:
        return f"{n / 1e3:.0f}k"
    return f"{n:.0f}"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("dir", help="the directory map_builder_bench --export-mesh wrote")
    parser.add_argument("--runs", type=int, default=5, help="full Open3D runs per case (median; default 5)")
    parser.add_argument("--budget", type=float, default=60.0,
                        help="seconds of Open3D time per case before it is sampled (default 60)")
    args = parser.parse_args()

    with open(os.path.join(args.dir, "cases.json")) as f:
        manifest = json.load(f)
    print(f"Open3D {o3d.__version__}; map_builder with {manifest['threads']} threads; "
          f"Open3D median of up to {args.runs} runs, budget {args.budget:.0f} s per case", flush=True)
    rows, results = [], []
    for name in manifest["cases"]:
        with open(os.path.join(args.dir, name)) as f:
            case = json.load(f)
        xyz, tri = read_ply(os.path.join(args.dir, case["ply"]))
        mesh = o3d.geometry.TriangleMesh(o3d.utility.Vector3dVector(xyz), o3d.utility.Vector3iVector(tri))
        print(f"[peers] {case['id']}: {case['cells']} cells, {len(tri)} triangles", file=sys.stderr, flush=True)
        timing, grid = measure(mesh, case, args.runs, args.budget)
        agree = agreement(grid, case, os.path.join(args.dir, case["occupancy"])) if grid and case["occupancy"] else None
        fast, fast_1 = case["fast_seconds"], case["fast_1thread_seconds"]
        ratio = timing["median_s"] / fast if fast > 0 else None
        ratio_1 = timing["median_s"] / fast_1 if fast_1 > 0 else None
        result = dict(id=case["id"], cells=case["cells"], triangles=len(tri), open3d=timing,
                      map_builder_fast_s=fast, map_builder_fast_1thread_s=fast_1, ratio=ratio,
                      ratio_1thread=ratio_1, agreement=agree)
        results.append(result)
        mode = "full" if timing["mode"] == "full" else f"sampled {timing['slabs']}/{timing['of_slabs']} slabs"
        agree_text = "-" if agree is None else \
            f"{agree['both']} both, {agree['open3d_only']} O3D only, {agree['map_builder_only']} ours only"
        rows.append([case["id"], fmt_count(case["cells"]), fmt_count(len(tri)), fmt_s(timing["median_s"]), mode,
                     fmt_count(case["cells"] / timing["median_s"]), fmt_s(fast), fmt_count(case["cells"] / fast),
                     fmt_ratio(ratio), fmt_ratio(ratio_1), agree_text])

    header = ["case", "cells", "tris", "Open3D", "mode", "O3D cells/s", "fast", "fast cells/s", "O3D/fast",
              "O3D/fast 1T", "occupied cells"]
    widths = [max(len(str(r[c])) for r in rows + [header]) for c in range(len(header))]
    print()
    for r in [header, None] + rows:
        if r is None:
            print("-" * (sum(widths) + 2 * (len(widths) - 1)))
            continue
        print("  ".join(str(v).ljust(w) if c == 0 or c == len(r) - 1 else str(v).rjust(w)
                        for c, (v, w) in enumerate(zip(r, widths))))
    print()
    for label, selected in (("every case", results), ("cases >= 1M cells", [r for r in results if r["cells"] >= 1e6])):
        measured = [r for r in selected if r["ratio"]]
        if not measured:
            continue
        worst = min(measured, key=lambda r: r["ratio"])
        worst_1 = min(measured, key=lambda r: r["ratio_1thread"])
        status = "PASS" if worst["ratio"] >= TARGET_RATIO else "FAIL"
        print(f"[{status}] fast >= {TARGET_RATIO:.0f}x Open3D create_from_triangle_mesh_within_bounds, {label}: "
              f"slowest {fmt_ratio(worst['ratio'])} ({worst['id']}); one thread against Open3D's one: slowest "
              f"{fmt_ratio(worst_1['ratio_1thread'])} ({worst_1['id']})")
    with open(os.path.join(args.dir, "peers.json"), "w") as f:
        json.dump({"open3d": o3d.__version__, "threads": manifest["threads"], "cases": results}, f, indent=2)
    print(f"written {os.path.join(args.dir, 'peers.json')}")


if __name__ == "__main__":
    main()
