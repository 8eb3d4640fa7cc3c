#include "map_builder/reference/fcl_voxelizer.h"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/collision_object.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "map_builder/util/errors.h"
#include "map_builder/util/parallel_for.h"

namespace map_builder::core
{
namespace
{
using MeshModel = fcl::BVHModel<fcl::OBBRSSd>;

/// The mesh as FCL sees it, built once; null when the mesh has no finite triangle.
struct FclMesh
{
  std::shared_ptr<MeshModel> model;
  std::unique_ptr<fcl::CollisionObjectd> object;
  Eigen::AlignedBox3d bounds;

  explicit FclMesh(const TriangleMesh& mesh)
  {
    std::vector<fcl::Vector3d> vertices;
    std::vector<fcl::Triangle> triangles;
    vertices.reserve(3 * mesh.size());
    triangles.reserve(mesh.size());
    for (const Triangle& triangle : mesh.triangles)
    {
      // Like the fast voxeliser, a triangle with a non-finite coordinate meets no cell.
      if (!(triangle[0].allFinite() && triangle[1].allFinite() && triangle[2].allFinite()))
        continue;
      const int first = int(vertices.size());
      for (const Eigen::Vector3d& vertex : triangle)
      {
        vertices.push_back(vertex);
        bounds.extend(vertex);
      }
      triangles.emplace_back(first, first + 1, first + 2);
    }
    if (triangles.empty())
      return;
    model = std::make_shared<MeshModel>();
    if (model->beginModel(int(triangles.size()), int(vertices.size())) != fcl::BVH_OK ||
        model->addSubModel(vertices, triangles) != fcl::BVH_OK || model->endModel() != fcl::BVH_OK)
      throw MapBuilderError("reference voxelizer: FCL could not build a BVH of " + std::to_string(triangles.size()) +
                            " triangles");
    object = std::make_unique<fcl::CollisionObjectd>(model);
  }

  /// The reference decision: the box object, already sized g, placed at `centre`, collides with the mesh.
  bool collides(fcl::CollisionObjectd& box, const Eigen::Vector3d& centre) const
  {
    box.setTranslation(centre);
    box.computeAABB();
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    fcl::collide(object.get(), &box, request, result);
    return result.isCollision();
  }
};

fcl::CollisionObjectd makeBox(double size)
{
  return fcl::CollisionObjectd(std::make_shared<fcl::Boxd>(size, size, size));
}
}  // namespace

struct ReferenceVoxelizer::CellProbe::Impl
{
  explicit Impl(const TriangleMesh& mesh) : fcl_mesh(mesh) {}
  FclMesh fcl_mesh;
};

ReferenceVoxelizer::CellProbe::CellProbe(const TriangleMesh& mesh) : impl_(std::make_unique<Impl>(mesh)) {}

ReferenceVoxelizer::CellProbe::~CellProbe() = default;

bool ReferenceVoxelizer::CellProbe::occupied(const GridSpec& spec, int i, int j, int k) const
{
  if (!impl_->fcl_mesh.object)
    return false;
  fcl::CollisionObjectd box = makeBox(spec.grid_size);
  return impl_->fcl_mesh.collides(box, cellCenter(spec, i, j, k));
}

DenseGrid ReferenceVoxelizer::voxelize(const TriangleMesh& mesh, const GridSpec& spec,
                                       const VoxelizeOptions& options) const
{
  spec.validate(std::numeric_limits<std::uint64_t>::max());
  DenseGrid grid(spec);
  const FclMesh fcl_mesh(mesh);
  if (fcl_mesh.object)
  {
    // Cells farther than `margin` from the mesh's bounding box cannot collide (FCL's tolerance is ~1e-6 m), so
    // they are not probed; this changes no answer and makes large empty grids affordable.
    const double margin = std::max(1e-4, 1e-3 * spec.grid_size);
    const Eigen::Vector3d reach_min = fcl_mesh.bounds.min().array() - margin;
    const Eigen::Vector3d reach_max = fcl_mesh.bounds.max().array() + margin;
    const int nx = spec.nx(), ny = spec.ny();
    parallelFor(
        ny * spec.nz(), options.threads,
        [&](int row)
        {
          const int j = row % ny, k = row / ny;
          if (cellLowerY(spec, j + 1) < reach_min.y() || cellLowerY(spec, j) > reach_max.y() ||
              cellLowerZ(spec, k + 1) < reach_min.z() || cellLowerZ(spec, k) > reach_max.z())
            return;
          fcl::CollisionObjectd box = makeBox(spec.grid_size);
          for (int i = 0; i < nx; ++i)
          {
            if (cellLowerX(spec, i + 1) < reach_min.x() || cellLowerX(spec, i) > reach_max.x())
              continue;
            if (fcl_mesh.collides(box, cellCenter(spec, i, j, k)))
              grid.set(i, j, k, 1);
          }
        },
        options.progress);
  }
  if (options.fill_interior)
    fillInterior(grid);
  if (options.progress)
    options.progress(1.0);
  return grid;
}

}  // namespace map_builder::core