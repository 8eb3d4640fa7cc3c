"""Prints the demo's summary: the grid, the set_grid response, the files and a text picture.

Usage: demo_summary.py RESPONSE_YAML MAP_PGM ox oy oz g nx ny hi lo  (file list on stdin)
"""
import sys

import yaml


def read_pgm(path):
    with open(path, "rb") as f:
        data = f.read()
    fields, pos = [], 0
    while len(fields) < 4:  # magic, width, height, maxval; skip comments
        while data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        end = pos
        while not data[end:end + 1].isspace():
            end += 1
        fields.append(data[pos:end].decode())
        pos = end
    width, height = int(fields[1]), int(fields[2])
    pixels = data[pos + 1:pos + 1 + width * height]
    return width, height, pixels


def text_picture(width, height, pixels, columns=72):
    step = max(1, -(-width // columns))
    rows = []
    for top in range(0, height, 2 * step):  # terminal cells are about twice as tall as wide
        row = ""
        for left in range(0, width, step):
            occupied = any(pixels[y * width + x] == 0
                           for y in range(top, min(top + 2 * step, height))
                           for x in range(left, min(left + step, width)))
            row += "#" if occupied else "."
        rows.append(row)
    return "\n".join(rows)


def main():
    response = yaml.safe_load(open(sys.argv[1]))
    ox, oy, oz, g = (float(v) for v in sys.argv[3:7])
    nx, ny, hi, lo = (int(v) for v in sys.argv[7:11])
    files = [line.strip() for line in sys.stdin if line.strip()]
    print("map_builder demo: sample world")
    print(f"  grid          origin ({ox}, {oy}, {oz}) m, cell {g} m, {nx} x {ny} x ({hi} above + {lo} below)"
          f" = {nx * ny * (hi + lo)} cells")
    print(f"  occupied      {response['occupied_cells_3d']} cells in 3D, {response['occupied_cells_2d']} in 2D")
    print(f"  build time    {response['build_seconds']:.3f} s")
    print(f"  details       {response['message']}")
    print("  files")
    for name in files:
        print(f"    {name}")
    width, height, pixels = read_pgm(sys.argv[2])
    print(f"\n2D map ({width} x {height} cells, '#' occupied, top = +y):")
    print(text_picture(width, height, pixels))


if __name__ == "__main__":
    main()
