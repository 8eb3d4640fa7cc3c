// The 2D projection (doc/contract.md section 3). Grids use g = 1/8 and origins on multiples of 1/8, so every cell bound
// and every face below is an exact binary fraction and the expected cells follow from the closed-prism rule by hand.

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <functional>
#include <vector>

#include "map_builder/build/projection_2d.h"
#include "map_builder/util/errors.h"
#include "map_builder/voxel/voxelizer.h"
#include "test_helpers.h"

namespace map_builder::core
{
namespace
{
using Vec = Eigen::Vector3d;

using test::boxMesh;
using test::makeSpec;

void expectMap(const std::vector<std::uint8_t>& map, const GridSpec& spec,
               const std::function<bool(int, int)>& expected)
{
  ASSERT_EQ(map.size(), std::size_t(spec.nx()) * std::size_t(spec.ny()));
  int wrong = 0;
  for (int j = 0; j < spec.ny(); ++j)
    for (int i = 0; i < spec.nx(); ++i)
    {
      const std::uint8_t value = map[std::size_t(i) + std::size_t(spec.nx()) * std::size_t(j)];
      EXPECT_TRUE(value == 0 || value == 1) << int(value);
      if ((value != 0) != expected(i, j) && ++wrong <= 10)
        ADD_FAILURE() << "map cell (" << i << ", " << j << ") is " << int(value);
    }
  EXPECT_EQ(wrong, 0);
}

/// OR over layers [k_begin, k_end) of the grid, computed directly.
std::function<bool(int, int)> layersOr(const DenseGrid& grid, int k_begin, int k_end)
{
  return [&grid, k_begin, k_end](int i, int j)
  {
    for (int k = k_begin; k < k_end; ++k)
      if (grid.occupied(i, j, k))
        return true;
    return false;
  };
}

TriangleMesh scene()
{
  TriangleMesh mesh = boxMesh(Vec(0, 0, -0.25), Vec(4, 3, 0));  // floor slab, top at z = 0
  mesh.append(boxMesh(Vec(1, 1, 0), Vec(1.5, 1.5, 0.5)));       // obstacle
  mesh.append(boxMesh(Vec(-0.3, -0.2, 0), Vec(0.3, 0.2, 1.3),
                      Eigen::Affine3d(Eigen::Translation3d(2.6, 1.7, 0.2) * Eigen::AngleAxisd(0.4, Vec(0.3, 0.2, 1)))));
  return mesh;
}

TEST(Projection, DefaultIsOrOverLayersAtOrAboveOrigin)
{
  const TriangleMesh mesh = scene();
  for (double shift : { 0.0, 0.37 })
  {
    const GridSpec spec = makeSpec(-0.5 + shift * 0.125, -0.5, shift * 0.125, 0.125, 40, 32, 14, 4);
    const DenseGrid surface = FastVoxelizer().voxelize(mesh, spec);
    expectMap(project2d(mesh, surface, ProjectionOptions()), spec, layersOr(surface, 4, 18));
    VoxelizeOptions fill;
    fill.fill_interior = true;
    const DenseGrid filled = FastVoxelizer().voxelize(mesh, spec, fill);
    expectMap(project2d(mesh, filled, ProjectionOptions(), true), spec, layersOr(filled, 4, 18));
    // A max height at or above the grid's top changes nothing.
    ProjectionOptions high;
    high.max_height_m = 14 * 0.125;
    expectMap(project2d(mesh, surface, high), spec, layersOr(surface, 4, 18));
  }
  // No layer above origin_z: nothing projects.
  const GridSpec below_only = makeSpec(-0.5, -0.5, 0, 0.125, 40, 32, 0, 4);
  const DenseGrid grid = FastVoxelizer().voxelize(mesh, below_only);
  EXPECT_GT(grid.occupiedCount(), 0u);
  expectMap(project2d(mesh, grid, ProjectionOptions()), below_only, [](int, int) { return false; });
}

// A clearance of 2 g and a max height of 5 g put the prism's ends exactly on cell planes (oz + 2*g is the same
// double as cellLowerZ(LO + 2)), so the prism is exactly the union of layers LO + 2 .. LO + 4 and the exact test
// must equal their OR.
TEST(Projection, PrismOnCellPlanesEqualsTheirLayers)
{
  const TriangleMesh mesh = scene();
  const double g = 0.125;
  const GridSpec spec = makeSpec(-0.5, -0.5, 0, g, 40, 32, 14, 4);
  const DenseGrid surface = FastVoxelizer().voxelize(mesh, spec);
  ProjectionOptions options;
  options.ground_clearance_m = 2 * g;
  options.max_height_m = 5 * g;
  expectMap(project2d(mesh, surface, options, false, 2), spec, layersOr(surface, 6, 9));
  options.max_height_m = 0.0;
  expectMap(project2d(mesh, surface, options, false, 1), spec, layersOr(surface, 6, 18));
}

// Floor slab top at z = 0 = origin_z: with the default rule the floor fills its footprint (layer LO touches the
// top face); a clearance of 0.01 m lifts the prism off it and only the obstacle [1, 1.5]^2 remains. On
// x0 = -0.5, g = 1/8: floor x [0, 4] -> i in [3, 36], y [0, 3] -> j in [3, 28]; obstacle -> i, j in [11, 16].
TEST(Projection, GroundClearanceDropsTheFloor)
{
  TriangleMesh mesh = boxMesh(Vec(0, 0, -0.25), Vec(4, 3, 0));
  mesh.append(boxMesh(Vec(1, 1, 0), Vec(1.5, 1.5, 0.5)));
  const GridSpec spec = makeSpec(-0.5, -0.5, 0, 0.125, 40, 32, 8, 4);
  const auto floor = [](int i, int j) { return i >= 3 && i <= 36 && j >= 3 && j <= 28; };
  const auto obstacle = [](int i, int j) { return i >= 11 && i <= 16 && j >= 11 && j <= 16; };
  for (bool fill : { false, true })
  {
    VoxelizeOptions voxelize;
    voxelize.fill_interior = fill;
    const DenseGrid grid = FastVoxelizer().voxelize(mesh, spec, voxelize);
    expectMap(project2d(mesh, grid, ProjectionOptions(), fill), spec, floor);
    ProjectionOptions clear;
    clear.ground_clearance_m = 0.01;
    expectMap(project2d(mesh, grid, clear, fill), spec, obstacle);
  }
  // A clearance above the grid's top leaves an empty prism.
  ProjectionOptions too_high;
  too_high.ground_clearance_m = 2.0;
  expectMap(project2d(mesh, FastVoxelizer().voxelize(mesh, spec), too_high), spec, [](int, int) { return false; });
}

// A table: top [0, 1] x [0, 0.75] x [0.75, 0.8125] on four legs of 1/16 m from the floor to 0.75. With x0 = y0 =
// -0.5 and g = 1/8, the top covers i in [3, 12], j in [3, 10]; the legs at x [0, 1/16] and [15/16, 1] cover
// i in {3, 4} and {11, 12}, at y [0, 1/16] and [11/16, 3/4] cover j in {3, 4} and {9, 10}. Below the top
// (max height 0.74) only the legs remain; a max height of exactly 0.75 touches the top's underside.
TEST(Projection, MaxHeightLetsTheRobotPassUnderATable)
{
  TriangleMesh table = boxMesh(Vec(0, 0, 0.75), Vec(1, 0.75, 0.8125));
  for (double x : { 0.0, 0.9375 })
    for (double y : { 0.0, 0.6875 })
      table.append(boxMesh(Vec(x, y, 0), Vec(x + 0.0625, y + 0.0625, 0.75)));
  const GridSpec spec = makeSpec(-0.5, -0.5, 0, 0.125, 16, 14, 8, 0);
  const DenseGrid grid = FastVoxelizer().voxelize(table, spec);
  const auto top = [](int i, int j) { return i >= 3 && i <= 12 && j >= 3 && j <= 10; };
  const auto legs = [](int i, int j)
  { return (i == 3 || i == 4 || i == 11 || i == 12) && (j == 3 || j == 4 || j == 9 || j == 10); };
  expectMap(project2d(table, grid, ProjectionOptions()), spec, top);
  ProjectionOptions under;
  under.max_height_m = 0.74;
  expectMap(project2d(table, grid, under), spec, legs);
  under.max_height_m = 0.75;
  expectMap(project2d(table, grid, under), spec, top);
  under.max_height_m = 0.5;
  under.ground_clearance_m = 0.1;
  expectMap(project2d(table, grid, under, false, 3), spec, legs);
}

// A solid block x [0.25, 1.75], y [0.25, 1.25], z [-0.5, 1.5] and the prism z [0.25, 1.0]: the mesh meets the
// prism only in the side walls (the columns whose square is not strictly inside the block's footprint); with
// interior fill the block's filled cells occupy the inner columns too. On x0 = y0 = 0, g = 1/8: the footprint is
// i in [1, 14], j in [1, 10]; strictly inside i in [3, 12], j in [3, 8].
TEST(Projection, InteriorFillOccupiesPrismsInsideSolids)
{
  const TriangleMesh block = boxMesh(Vec(0.25, 0.25, -0.5), Vec(1.75, 1.25, 1.5));
  const GridSpec spec = makeSpec(0, 0, 0, 0.125, 16, 12, 16, 8);
  ProjectionOptions options;
  options.ground_clearance_m = 0.25;
  options.max_height_m = 1.0;
  const auto footprint = [](int i, int j) { return i >= 1 && i <= 14 && j >= 1 && j <= 10; };
  const auto walls = [&](int i, int j) { return footprint(i, j) && !(i >= 3 && i <= 12 && j >= 3 && j <= 8); };
  const DenseGrid surface = FastVoxelizer().voxelize(block, spec);
  expectMap(project2d(block, surface, options), spec, walls);
  VoxelizeOptions fill;
  fill.fill_interior = true;
  const DenseGrid filled = FastVoxelizer().voxelize(block, spec, fill);
  expectMap(project2d(block, filled, options, true), spec, footprint);
  // Filled cells count only when the caller says the grid was filled.
  expectMap(project2d(block, filled, options, false), spec, walls);
}

TEST(Projection, InvalidOptionsAreRefused)
{
  const TriangleMesh mesh = boxMesh(Vec(0, 0, 0), Vec(1, 1, 1));
  const GridSpec spec = makeSpec(0, 0, 0, 0.125, 8, 8, 8, 0);
  const DenseGrid grid = FastVoxelizer().voxelize(mesh, spec);
  ProjectionOptions negative;
  negative.ground_clearance_m = -0.1;
  EXPECT_THROW(project2d(mesh, grid, negative), ParameterError);
  ProjectionOptions not_a_number;
  not_a_number.max_height_m = NAN;
  EXPECT_THROW(project2d(mesh, grid, not_a_number), ParameterError);
  try
  {
    project2d(mesh, grid, negative);
  }
  catch (const ParameterError& e)
  {
    EXPECT_NE(std::string(e.what()).find("ground_clearance"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace map_builder::core