#include "map_builder/build/projection_2d.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "map_builder/util/errors.h"
#include "map_builder/util/parallel_for.h"
#include "map_builder/voxel/voxelizer.h"
#include "voxel/internal/voxelizer_internal.h"

namespace map_builder::core
{
namespace
{
void checkHeight(const char* name, double value)
{
  if (!(std::isfinite(value) && value >= 0.0))
  {
    std::ostringstream message;
    message << "projection option " << name << " = " << value << ": must be finite and >= 0";
    throw ParameterError(message.str());
  }
}
}  // namespace

bool exactProjectionRange(const GridSpec& spec, const ProjectionOptions& options, double& z_low, double& z_high)
{
  checkHeight("ground_clearance", options.ground_clearance_m);
  checkHeight("projection_max_height", options.max_height_m);
  const bool use_max =
      options.max_height_m > 0.0 && options.max_height_m < double(spec.grid_number_z_hi) * spec.grid_size;
  if (options.ground_clearance_m == 0.0 && !use_max)
    return false;
  z_low = spec.origin_z + options.ground_clearance_m;
  z_high = use_max ? spec.origin_z + options.max_height_m : cellLowerZ(spec, spec.nz());
  return true;
}

std::vector<std::uint8_t> project2d(const TriangleMesh& mesh, const DenseGrid& grid, const ProjectionOptions& options,
                                    bool interior_filled, int threads)
{
  const GridSpec& spec = grid.spec();
  double z_low = 0.0, z_high = 0.0;
  const bool exact = exactProjectionRange(spec, options, z_low, z_high);
  const int nx = spec.nx(), ny = spec.ny(), nz = spec.nz(), lo = spec.grid_number_z_lo;
  const std::size_t layer = std::size_t(spec.layerCellCount());
  std::vector<std::uint8_t> map(layer, 0);
  if (layer == 0)
    return map;
  const CellArray& cells = grid.cells();

  if (!exact)
  {
    // The original rule: any occupied cell at or above origin_z. Rows are independent: split them, unless the grid
    // is too small to be worth a thread.
    const int blocks = std::min(ny, 64);
    const bool small = layer * std::size_t(nz - lo) < (std::size_t(1) << 22);
    parallelFor(blocks, small ? 1 : threads,
                [&](int block)
                {
                  const std::size_t begin = std::size_t(nx) * std::size_t(std::int64_t(ny) * block / blocks);
                  const std::size_t end = std::size_t(nx) * std::size_t(std::int64_t(ny) * (block + 1) / blocks);
                  std::uint8_t* __restrict out = map.data();
                  for (int k = lo; k < nz; ++k)
                  {
                    const std::uint8_t* __restrict src = cells.data() + layer * std::size_t(k);
                    for (std::size_t c = begin; c < end; ++c)
                      out[c] |= src[c];
                  }
                  for (std::size_t c = begin; c < end; ++c)
                    out[c] = out[c] != 0;
                });
    return map;
  }

  // The exact rule: the closed prism over each cell meets the mesh. The prism is one box per (i, j).
  if (!(z_low <= z_high))
    return map;  // an empty prism (clearance above the top)
  detail::CellBounds prism = detail::gridCellBounds(spec);
  prism.axis[2] = { z_low, z_high };
  detail::rasterizeTriangles(mesh, prism, map.data(), threads);

  if (interior_filled && z_low < z_high)
  {
    // Cells that interior fill occupied (filled but not surface) count where they overlap the prism with
    // positive thickness; surface cells are already represented by the mesh test above.
    VoxelizeOptions surface_options;
    surface_options.threads = threads;
    const DenseGrid surface = FastVoxelizer().voxelize(mesh, spec, surface_options);
    for (int k = 0; k < nz; ++k)
    {
      if (!(cellLowerZ(spec, k + 1) > z_low && cellLowerZ(spec, k) < z_high))
        continue;
      const std::uint8_t* filled = cells.data() + layer * std::size_t(k);
      const std::uint8_t* touched = surface.cells().data() + layer * std::size_t(k);
      for (std::size_t c = 0; c < layer; ++c)
        map[c] |= std::uint8_t(filled[c] != 0 && touched[c] == 0);
    }
  }
  return map;
}

}  // namespace map_builder::core