# The exact dense 3D grid: data[i + NX*(j + NY*k)] is 1 for an occupied cell, 0 for a free one.
Header header
GridSpec spec
uint8[] data
