"""Mass load of a Gazebo model collection through map_builder_cli --load-only (see scripts/mass_load).

Each model is loaded as `<include><uri>model://NAME</uri></include>` in a world of its own, with
GAZEBO_MODEL_PATH set to the collection, so it meets the same URI lookup, model.config rules and
nested includes as in a user's world. A model counts as having collision geometry when its SDF
file (the one model.config names, highest version first) has a <collision> or includes other
models; heightmap models and models whose files are missing from this copy are counted apart.
"""

import argparse
import concurrent.futures
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time


def find_cli(repo, given):
    if given:
        return given
    for candidate in (os.path.join(repo, ".ws", "devel", "lib", "map_builder", "map_builder_cli"),
                      os.path.join(repo, ".ws", "build_core", "map_builder_cli")):
        if os.access(candidate, os.X_OK):
            return candidate
    found = shutil.which("map_builder_cli")
    if not found:
        sys.exit("mass_load: no map_builder_cli found: build the workspace (scripts/test) or give --cli")
    return found


def model_sdf(folder):
    """The SDF file model.config names, the highest version first (as sdformat picks), or None.

    Read with a regular expression: model.config files are often not XML a strict parser takes
    (a blank line before the declaration), and Gazebo's TinyXML reads them anyway."""
    best = None
    for version, name in re.findall(r'<sdf[^>]*version\s*=\s*["\']([^"\']*)["\'][^>]*>\s*([^<\s]+)\s*</sdf>',
                                    read_text(os.path.join(folder, "model.config"))):
        key = tuple(int(p) for p in re.findall(r"\d+", version))
        if best is None or key > best[0]:
            best = (key, name)
    return os.path.join(folder, best[1]) if best else None


def read_text(path):
    try:
        with open(path, "rb") as f:
            return f.read().decode("utf-8", "replace")
    except OSError:
        return ""


def classify(collection, name, missing):
    """'collision', 'no collision', 'heightmap' or 'files missing', from the model's own SDF file.

    'files missing': the file names a model:// folder the collection lacks, or a file of the
    --missing list (by its name)."""
    sdf = model_sdf(os.path.join(collection, name))
    text = read_text(sdf) if sdf else ""
    for other in re.findall(r"model://([^/<\s]+)", text):
        if not os.path.isdir(os.path.join(collection, other)):
            return "files missing"
    if any(path.split("/")[0] == name and os.path.basename(path) in text for path in missing):
        return "files missing"
    collisions = re.findall(r"<collision\b.*?</collision>", text, re.S)
    if any("<heightmap" in c for c in collisions):
        return "heightmap"
    if collisions or "<include" in text:
        return "collision"
    return "no collision"


def load(cli, collection, name, timeout, work):
    world = os.path.join(work, name + ".world")
    with open(world, "w") as f:
        f.write('<?xml version="1.0"?>\n<sdf version="1.6"><world name="mass_load">'
                "<include><uri>model://%s</uri></include></world></sdf>\n" % name)
    env = dict(os.environ)
    env["GAZEBO_MODEL_PATH"] = collection + (":" + env["GAZEBO_MODEL_PATH"] if env.get("GAZEBO_MODEL_PATH") else "")
    start = time.monotonic()
    try:
        done = subprocess.run([cli, "--load-only", "--model", world], cwd=work, env=env, capture_output=True,
                              text=True, errors="replace", timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", 0, "no answer within %g s" % timeout, timeout
    seconds = time.monotonic() - start
    if done.returncode < 0:
        return "crash", 0, "signal %d" % -done.returncode, seconds
    if done.returncode != 0:
        lines = [l for l in done.stderr.splitlines() if l.startswith("map_builder_cli: ") and "warning:" not in l]
        message = lines[-1][len("map_builder_cli: "):] if lines else done.stderr.strip()[-300:]
        return "error", 0, message.replace(world, name + ".world"), seconds
    triangles = re.search(r"(\d+) triangles", done.stdout)
    warnings = re.search(r"^warnings\s+(\d+)", done.stdout, re.M)
    return ("mapped", int(triangles.group(1)) if triangles else 0,
            "%s warning(s)" % (warnings.group(1) if warnings else "?"), seconds)


def main():
    parser = argparse.ArgumentParser(description="Loads every model of a Gazebo model collection.")
    parser.add_argument("folder")
    parser.add_argument("--repo", required=True)
    parser.add_argument("--timeout", type=float, default=120.0, help="seconds per model (default 120)")
    parser.add_argument("--jobs", type=int, default=2, help="models loaded at once (default 2)")
    parser.add_argument("--cli", help="map_builder_cli to run (default: this checkout's build)")
    parser.add_argument("--missing", help="file listing paths (relative to FOLDER) absent from this copy")
    args = parser.parse_args()

    collection = os.path.abspath(args.folder)
    cli = find_cli(args.repo, args.cli)
    missing = []
    if args.missing:
        with open(args.missing) as f:
            missing = [l.strip() for l in f if l.strip()]
    names = sorted(n for n in os.listdir(collection) if os.path.isfile(os.path.join(collection, n, "model.config")))
    if not names:
        sys.exit("mass_load: %s holds no model folder (none has a model.config)" % collection)

    rows = {}
    work = tempfile.mkdtemp(prefix="map_builder_mass_load_")
    try:
        with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
            futures = {pool.submit(load, cli, collection, n, args.timeout, work): n for n in names}
            for future in concurrent.futures.as_completed(futures):
                rows[futures[future]] = future.result()
    finally:
        shutil.rmtree(work, ignore_errors=True)

    kinds = {n: classify(collection, n, missing) for n in names}
    width = max(len(n) for n in names)
    print("%-*s  %-13s %-8s %9s  %s" % (width, "model", "kind", "result", "triangles", "warnings / error"))
    for n in names:
        result, triangles, note, _ = rows[n]
        print("%-*s  %-13s %-8s %9d  %s" % (width, n, kinds[n], result, triangles, note))

    def count(kind=None, result=None):
        return sum(1 for n in names if (kind is None or kinds[n] == kind) and (result is None or rows[n][0] == result))

    with_collision = count("collision")
    mapped = count("collision", "mapped")
    print()
    print("models %d: with collision geometry %d, heightmap %d (mapped %d), files missing from this collection %d "
          "(mapped %d), no collision geometry %d" % (len(names), with_collision, count("heightmap"),
                                                     count("heightmap", "mapped"), count("files missing"),
                                                     count("files missing", "mapped"), count("no collision")))
    print("with collision geometry: mapped %d (%d of them with warnings), refused %d, crashed %d, timed out %d: "
          "%.1f %% mapped" % (mapped, sum(1 for n in names if kinds[n] == "collision" and rows[n][0] == "mapped"
                                              and not rows[n][2].startswith("0 ")),
                              count("collision", "error"), count("collision", "crash"), count("collision", "timeout"),
                              100.0 * mapped / with_collision if with_collision else 0.0))
    print("all models: crashed %d, timed out %d; slowest load %.1f s"
          % (count(result="crash"), count(result="timeout"), max(r[3] for r in rows.values())))
    return 0 if count(result="crash") == 0 and count(result="timeout") == 0 else 1


if __name__ == "__main__":
    sys.exit(main())
