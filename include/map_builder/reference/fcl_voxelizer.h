#pragma once

// The FCL reference voxeliser (library map_builder_reference): only the tests, the benchmark and
// the exactness checks link it, so the installed node and CLI do not depend on FCL.

#include <memory>
#include <string>

#include "map_builder/voxel/voxelizer.h"

namespace map_builder::core
{
/**
 * The reference of doc/contract.md section 2: an fcl::Box(g, g, g) at every cell centre collided with an
 * fcl::BVHModel<OBBRSS> of the mesh. Slow (a few 1e5 cells per second) but it is the definition
 * the fast voxeliser is tested against. FCL decides cells within ~1e-6 m of touching by rounding.
 */
class ReferenceVoxelizer
{
public:
  /// Short name for logs and the benchmark.
  std::string name() const { return "reference"; }
  /// @throws GridSpecError when `spec` is invalid (validated with no cell limit).
  DenseGrid voxelize(const TriangleMesh& mesh, const GridSpec& spec,
                     const VoxelizeOptions& options = VoxelizeOptions()) const;

  /// The reference decision for one cell, for sampling large grids (benchmark, tests).
  /// Builds nothing per call: construct once with the mesh.
  class CellProbe
  {
  public:
    explicit CellProbe(const TriangleMesh& mesh);
    ~CellProbe();
    CellProbe(const CellProbe&) = delete;
    CellProbe& operator=(const CellProbe&) = delete;
    bool occupied(const GridSpec& spec, int i, int j, int k) const;

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
  };
};

}  // namespace map_builder::core
