#!/usr/bin/python3
"""Maps N randomised variants of one Gazebo world (its models moved) two ways, side by side:
N separate map_builder_cli runs, and one Python process (map_builder_py) mapping them in turn.
Prints each variant's time both ways and the ratio, and checks that both wrote the same files.

  bench/world_variants.py --cli BUILD/map_builder_cli --python-path BUILD/python \\
      --world WORLD.world [--count 20] [--grid-size 0.05] [--margin 0.2] [--seed 1]

The model folders come from the environment (GAZEBO_MODEL_PATH and the like), as for the CLI.
Every six-number <pose> of the world file (its models', wrapped includes' and includes') is
moved by up to 0.3 m in x and y and turned by up to 0.3 rad about z; the included model files
are left as they are. The variants are written next to the world (so
relative URIs resolve as for the original) and removed afterwards.
"""
import argparse
import pathlib
import random
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time


def variants(text, count, seed):
    rng = random.Random(seed)
    pose = re.compile(r"(<pose[^>]*>)([^<]+)(</pose>)")

    def move(match):
        values = [float(v) for v in match.group(2).split()]
        if len(values) != 6:
            return match.group(0)
        values[0] += rng.uniform(-0.3, 0.3)
        values[1] += rng.uniform(-0.3, 0.3)
        values[5] += rng.uniform(-0.3, 0.3)
        return match.group(1) + " ".join(repr(v) for v in values) + match.group(3)

    return [pose.sub(move, text) for _ in range(count)]


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cli", required=True)
    parser.add_argument("--python-path", required=True, help="folder holding the map_builder_py package")
    parser.add_argument("--world", required=True)
    parser.add_argument("--count", type=int, default=20)
    parser.add_argument("--grid-size", type=float, default=0.05)
    parser.add_argument("--margin", type=float, default=0.2)
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()

    sys.path.insert(0, args.python_path)
    import map_builder_py as mb

    world = pathlib.Path(args.world).resolve()
    files = []
    for i, text in enumerate(variants(world.read_text(), args.count, args.seed)):
        files.append(world.with_name(f".map_builder_variant_{i}{world.suffix}"))
        files[-1].write_text(text)
    out = pathlib.Path(tempfile.mkdtemp(prefix="map_builder_variants_"))
    try:
        cli_times, py_times = [], []
        for i, path in enumerate(files):
            start = time.monotonic()
            subprocess.run([args.cli, "--quiet", "--model", str(path), "--fit", str(args.grid_size), "--margin",
                            str(args.margin), "--out", str(out / "cli"), "--basename", f"v{i}"], check=True)
            cli_times.append(time.monotonic() - start)
        for i, path in enumerate(files):
            start = time.monotonic()
            model = mb.load(str(path))
            mb.build(model, model.fit(args.grid_size, margin=args.margin)).write(str(out / "py"), f"v{i}")
            py_times.append(time.monotonic() - start)
        names = sorted(p.name for p in (out / "cli").iterdir())
        same = names == sorted(p.name for p in (out / "py").iterdir()) and all(
            (out / "cli" / n).read_bytes() == (out / "py" / n).read_bytes() for n in names)
        print(f"{world.name}: {args.count} variants at {args.grid_size} m, {len(names)} files written each way")
        print("variant  CLI run [s]  in one Python process [s]  ratio")
        for i, (c, p) in enumerate(zip(cli_times, py_times)):
            print(f"{i:7d}  {c:11.3f}  {p:25.3f}  {c / p:5.1f}x")
        print(f"median   {statistics.median(cli_times):11.3f}  {statistics.median(py_times):25.3f}  "
              f"{statistics.median(cli_times) / statistics.median(py_times):5.1f}x"
              f"  (the first Python variant parses the model files; the others reuse them)")
        print(f"total    {sum(cli_times):11.3f}  {sum(py_times):25.3f}  {sum(cli_times) / sum(py_times):5.1f}x")
        print(f"files byte for byte the same: {'yes' if same else 'NO'}")
        return 0 if same else 1
    finally:
        for path in files:
            path.unlink()
        shutil.rmtree(out)


if __name__ == "__main__":
    sys.exit(main())
