// Fitted grids: the lattice origin, the cell counts at their borders (values whose decimal lattice
// points are not exact in floating point, negative coordinates, flat geometry), the ground plane,
// the z options, every refusal, and fits of fixture worlds and meshes whose bounds are known.

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "map_builder/build/grid_fitting.h"
#include "map_builder/build/map_building.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/octomap/octomap_conversion.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"
#include "test_helpers.h"

namespace map_builder::core
{
namespace
{
using test::boxMesh;
using test::makeSpec;

std::string fitFile(const std::string& name)
{
  return std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/fit/" + name;
}

LoadedModel boxModel(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi)
{
  LoadedModel model;
  model.mesh = boxMesh(lo, hi);
  return model;
}

void addFloor(LoadedModel& model, double z)
{
  InfinitePlane floor;
  floor.point = Eigen::Vector3d(3.0, -7.0, z);  // anywhere on the plane
  floor.normal = Eigen::Vector3d::UnitZ();
  floor.source = "test floor";
  model.planes.push_back(floor);
}

GridFitRequest request(double g, double margin)
{
  GridFitRequest r;
  r.grid_size = g;
  r.margin_m = margin;
  return r;
}

std::string fitError(const LoadedModel& model, const GridFitRequest& r, double clearance = 0.0,
                     std::uint64_t max_cells = DEFAULT_MAX_CELLS)
{
  try
  {
    fitGrid(model, r, clearance, max_cells);
  }
  catch (const GridSpecError& e)
  {
    return e.what();
  }
  ADD_FAILURE() << "the fit was not refused";
  return "";
}

/// Covers `box` in the grid's own arithmetic, and no boundary row of cells could go.
void expectTightCover(const GridSpec& spec, const Eigen::AlignedBox3d& box, bool z_tight = true)
{
  const Eigen::Vector3d lo = gridMin(spec), hi = gridMax(spec);
  for (int a = 0; a < 3; ++a)
  {
    EXPECT_LE(lo[a], box.min()[a]) << "axis " << a << " " << spec.toString();
    EXPECT_GE(hi[a], box.max()[a]) << "axis " << a << " " << spec.toString();
    if (a == 2 && !z_tight)
      continue;
    const int n = a == 0 ? spec.nx() : a == 1 ? spec.ny() : spec.nz();
    if (n == 1)
      continue;
    const double second_lower = a == 0 ? cellLowerX(spec, 1) : a == 1 ? cellLowerY(spec, 1) : cellLowerZ(spec, 1);
    const double last_lower = a == 0   ? cellLowerX(spec, n - 1)
                              : a == 1 ? cellLowerY(spec, n - 1)
                                       : cellLowerZ(spec, n - 1);
    EXPECT_GT(second_lower, box.min()[a]) << "a cell too many below, axis " << a << " " << spec.toString();
    EXPECT_LT(last_lower, box.max()[a]) << "a cell too many above, axis " << a << " " << spec.toString();
  }
  EXPECT_TRUE(isLatticeAligned(spec)) << spec.toString();
}

// Box x [0.12, 0.93], y [-0.41, 0.27], z [0, 0.8], margin 0.05, g = 0.1 (worked by hand):
// x [0.07, 0.98] -> origin 0, 10 cells (1.0 >= 0.98 > 0.9); y [-0.46, 0.32] -> origin -0.5,
// 9 cells (-0.5 + 0.9 = 0.4 >= 0.32 > 0.3); z [-0.05, 0.85] -> bottom -0.1, 10 layers.
const Eigen::Vector3d BOX_LO(0.12, -0.41, 0.0), BOX_HI(0.93, 0.27, 0.8);

TEST(GridFitting, ByHandWithoutAGroundPlane)
{
  // z [0, 0.8] with the margin is [-0.05, 0.85]: 0 is inside it, and is the floor, treated as a
  // ground plane at 0 (origin_z 0.1 with ground_clearance 0; 2 layers below, 8 above).
  FittedGrid fit = fitGrid(boxModel(BOX_LO, BOX_HI), request(0.1, 0.05), 0.0, DEFAULT_MAX_CELLS);
  EXPECT_EQ(fit.spec, makeSpec(0.0, -0.5, 0.1, 0.1, 10, 9, 8, 2)) << fit.spec.toString();
  expectTightCover(fit.spec, fit.covered);
  EXPECT_NE(fit.origin_z_rule.find("floor (no ground plane; 0 is inside the z range) at z = 0"), std::string::npos)
      << fit.origin_z_rule;
  EXPECT_FALSE(fit.floor_z);  // no ground plane set it
  // Raised to z [0.3, 0.8]: [0.25, 0.85] does not hold 0, so origin_z is the grid's bottom, 0.2,
  // and 7 layers reach 0.9 >= 0.85.
  fit = fitGrid(boxModel({ 0.12, -0.41, 0.3 }, BOX_HI), request(0.1, 0.05), 0.0, DEFAULT_MAX_CELLS);
  EXPECT_EQ(fit.spec, makeSpec(0.0, -0.5, 0.2, 0.1, 10, 9, 7, 0)) << fit.spec.toString();
  expectTightCover(fit.spec, fit.covered);
  EXPECT_NE(fit.origin_z_rule.find("bottom"), std::string::npos) << fit.origin_z_rule;
  EXPECT_NE(fit.summary().find("10 x 9 x (7 above + 0 below)"), std::string::npos) << fit.summary();
}

TEST(GridFitting, GroundPlaneSetsOriginZAndWidensNothing)
{
  LoadedModel model = boxModel(BOX_LO, BOX_HI);
  addFloor(model, 0.0);
  // ground_clearance 0: the 2D prism starts at origin_z and is closed, so the floor at 0 must lie below
  // it: origin_z = 0.1; 2 layers below reach -0.1 <= -0.05, 8 above reach 0.9 >= 0.85.
  FittedGrid fit = fitGrid(model, request(0.1, 0.05), 0.0, DEFAULT_MAX_CELLS);
  EXPECT_EQ(fit.spec, makeSpec(0.0, -0.5, 0.1, 0.1, 10, 9, 8, 2)) << fit.spec.toString();
  ASSERT_TRUE(fit.floor_z);
  EXPECT_EQ(*fit.floor_z, 0.0);
  expectTightCover(fit.spec, fit.covered);
  // Any ground_clearance in (0, g]: origin_z on the floor, the prism starts above it.
  for (double clearance : { 0.02, 0.1 })
  {
    fit = fitGrid(model, request(0.1, 0.05), clearance, DEFAULT_MAX_CELLS);
    EXPECT_EQ(fit.spec, makeSpec(0.0, -0.5, 0.0, 0.1, 10, 9, 9, 1)) << clearance << " " << fit.spec.toString();
  }
  // A floor off the lattice, at 0.013: on 0 when the clearance clears it, else the next multiple.
  LoadedModel raised = boxModel(BOX_LO, BOX_HI);
  addFloor(raised, 0.013);
  EXPECT_EQ(fitGrid(raised, request(0.1, 0.05), 0.02, DEFAULT_MAX_CELLS).spec.origin_z, 0.0);
  EXPECT_EQ(fitGrid(raised, request(0.1, 0.05), 0.01, DEFAULT_MAX_CELLS).spec.origin_z, 0.1);
  // A tilted plane bounds nothing and sets nothing (the grid is the one without planes, z = 0 then
  // being the floor); the highest upward plane is the floor.
  LoadedModel tilted = boxModel(BOX_LO, BOX_HI);
  InfinitePlane slope;
  slope.normal = Eigen::Vector3d(0.0, 0.6, 0.8);
  slope.point = Eigen::Vector3d(0.0, 0.0, 0.4);
  tilted.planes.push_back(slope);
  EXPECT_EQ(fitGrid(tilted, request(0.1, 0.05), 0.0, DEFAULT_MAX_CELLS).spec,
            fitGrid(boxModel(BOX_LO, BOX_HI), request(0.1, 0.05), 0.0, DEFAULT_MAX_CELLS).spec);
  EXPECT_FALSE(fitGrid(tilted, request(0.1, 0.05), 0.0, DEFAULT_MAX_CELLS).floor_z);
  addFloor(tilted, -3.0);
  addFloor(tilted, 0.0);
  EXPECT_EQ(fitGrid(tilted, request(0.1, 0.05), 0.0, DEFAULT_MAX_CELLS).spec.origin_z, 0.1);
}

TEST(GridFitting, TheFloorStaysOutOfTheTwoDimensionalMap)
{
  LoadedModel model = boxModel(BOX_LO, BOX_HI);
  addFloor(model, 0.0);
  for (double clearance : { 0.0, 0.02 })
  {
    const FittedGrid fit = fitGrid(model, request(0.1, 0.05), clearance, DEFAULT_MAX_CELLS);
    BuildOptions options;
    options.projection.ground_clearance_m = clearance;
    TriangleMesh storage;
    const BuiltMaps maps = buildMaps(meshForGrid(model, fit.spec, storage), fit.spec, options);
    // Only the box's footprint: columns 1..9 ([0.1, 0.2] ... [0.9, 1.0] meet [0.12, 0.93]) times
    // rows 0..7 ([-0.5, -0.4] ... [0.2, 0.3] meet [-0.41, 0.27]).
    EXPECT_EQ(maps.occupied_2d, 9u * 8u) << "ground_clearance " << clearance;
    // The floor is in the 3D grid: every cell of the layer just below origin_z.
    const int k = fit.spec.grid_number_z_lo - 1;
    for (int j = 0; j < fit.spec.ny(); ++j)
      for (int i = 0; i < fit.spec.nx(); ++i)
        ASSERT_EQ(maps.grid.at(i, j, k), 1) << i << " " << j << " " << k;
  }
}

TEST(GridFitting, AFloorMadeOfTrianglesAtZeroStaysOutOfTheTwoDimensionalMap)
{
  // The box on a floor slab x [-0.3, 1.3], y [-0.6, 0.4], z [-0.04, 0] (a world whose floor is a
  // mesh): x [-0.35, 1.35] -> origin -0.4, 18 columns; y [-0.65, 0.45] -> -0.7, 12 rows. The box's
  // footprint is columns 5..13 ([0.1, 0.2] ... [0.9, 1.0]) times rows 2..9 ([-0.5, -0.4] ...
  // [0.2, 0.3]): 72 cells; with the slab's top in the 2D map it would be all 216.
  LoadedModel model = boxModel(BOX_LO, BOX_HI);
  model.mesh.append(boxMesh({ -0.3, -0.6, -0.04 }, { 1.3, 0.4, 0.0 }));
  for (double clearance : { 0.0, 0.02 })
  {
    const FittedGrid fit = fitGrid(model, request(0.1, 0.05), clearance, DEFAULT_MAX_CELLS);
    EXPECT_EQ(fit.spec, makeSpec(-4 * 0.1, -7 * 0.1, clearance == 0.0 ? 0.1 : 0.0, 0.1, 18, 12,
                                 clearance == 0.0 ? 8 : 9, clearance == 0.0 ? 2 : 1))
        << clearance << " " << fit.spec.toString();
    BuildOptions options;
    options.projection.ground_clearance_m = clearance;
    const BuiltMaps maps = buildMaps(model.mesh, fit.spec, options);
    EXPECT_EQ(maps.occupied_2d, 72u) << "ground_clearance " << clearance;
    for (int j = 0; j < fit.spec.ny(); ++j)
      for (int i = 0; i < fit.spec.nx(); ++i)
        ASSERT_EQ(maps.map2d[std::size_t(i + fit.spec.nx() * j)] != 0, i >= 5 && i <= 13 && j >= 2 && j <= 9)
            << i << " " << j;
  }
}

TEST(GridFitting, BordersOfTheLatticeInFloatingPoint)
{
  // 0.3 / 0.1 = 2.9999999999999996 and 3 * 0.1 = 0.30000000000000004 > 0.3: the origin is 0.2.
  LoadedModel flat;
  flat.mesh.triangles.push_back(
      { Eigen::Vector3d(0.3, 0.3, 0.3), Eigen::Vector3d(0.35, 0.3, 0.3), Eigen::Vector3d(0.3, 0.35, 0.3) });
  FittedGrid fit = fitGrid(flat, request(0.1, 0.0), 0.0, DEFAULT_MAX_CELLS);
  EXPECT_EQ(fit.spec, makeSpec(0.2, 0.2, 0.2, 0.1, 2, 2, 1, 0)) << fit.spec.toString();
  expectTightCover(fit.spec, fit.covered);
  // Exactly on the lattice (0.5 = 5 * 0.1): the geometry touches the bottom of one layer.
  LoadedModel on_lattice;
  on_lattice.mesh.triangles.push_back(
      { Eigen::Vector3d(0.5, 0.5, 0.5), Eigen::Vector3d(0.5, 0.5, 0.5), Eigen::Vector3d(0.5, 0.5, 0.5) });
  fit = fitGrid(on_lattice, request(0.1, 0.0), 0.0, DEFAULT_MAX_CELLS);
  EXPECT_EQ(fit.spec, makeSpec(0.5, 0.5, 0.5, 0.1, 1, 1, 1, 0)) << fit.spec.toString();
  // Negative: x [-0.3, -0.1]; -3 * 0.1 = -0.30000000000000004 is the origin, and 2 cells end at
  // -0.10000000000000003 < -0.1, so 3 are needed in the grid's arithmetic.
  fit = fitGrid(boxModel({ -0.3, 1.0, 1.0 }, { -0.1, 1.25, 1.5 }), request(0.1, 0.0), 0.0, DEFAULT_MAX_CELLS);
  EXPECT_EQ(fit.spec.origin_x, -3 * 0.1);
  EXPECT_EQ(fit.spec.grid_number_x, 3);
  expectTightCover(fit.spec, fit.covered);
}

TEST(GridFitting, RandomBoxesAreCoveredTightlyOnTheLattice)
{
  std::mt19937 random(14);
  std::uniform_real_distribution<double> coordinate(-50.0, 50.0), size(0.0, 7.0), margin(0.0, 1.0);
  const double cells[] = { 0.01, 0.025, 0.05, 0.1, 0.13, 0.2, 0.25, 1.0 / 3.0, 0.5 };
  for (int n = 0; n < 2000; ++n)
  {
    const Eigen::Vector3d lo(coordinate(random), coordinate(random), coordinate(random) / 10.0);
    const Eigen::Vector3d hi = lo + Eigen::Vector3d(size(random), size(random), size(random) / 2.0);
    const GridFitRequest r = request(cells[n % 9], n % 3 == 0 ? 0.0 : margin(random));
    const FittedGrid fit = fitGrid(boxModel(lo, hi), r, 0.0, DEFAULT_MAX_CELLS);
    ASSERT_NO_THROW(fit.spec.validate());
    const Eigen::AlignedBox3d expected(lo - Eigen::Vector3d::Constant(r.margin_m),
                                       hi + Eigen::Vector3d::Constant(r.margin_m));
    ASSERT_TRUE(fit.covered.isApprox(expected, 0.0));
    expectTightCover(fit.spec, expected);
    if (HasFailure())
      FAIL() << "box " << lo.transpose() << " .. " << hi.transpose() << " g " << r.grid_size << " margin "
             << r.margin_m;
  }
}

TEST(GridFitting, ZRangeAndOriginZ)
{
  LoadedModel model = boxModel(BOX_LO, BOX_HI);
  GridFitRequest r = request(0.1, 0.05);
  r.z_min = 0.2;
  r.z_max = 0.6;
  // [0.2, 0.6]: bottom 0.2, 0.2 + 4 * 0.1 = 0.6000000000000001 >= 0.6 > 0.2 + 3 * 0.1.
  EXPECT_EQ(fitGrid(model, r, 0.0, DEFAULT_MAX_CELLS).spec, makeSpec(0.0, -0.5, 0.2, 0.1, 10, 9, 4, 0));
  // The floor's origin_z (0.1) lies below the range: moved to its bottom.
  addFloor(model, 0.0);
  FittedGrid fit = fitGrid(model, r, 0.0, DEFAULT_MAX_CELLS);
  EXPECT_EQ(fit.spec, makeSpec(0.0, -0.5, 0.2, 0.1, 10, 9, 4, 0));
  EXPECT_NE(fit.origin_z_rule.find("moved to the bottom"), std::string::npos) << fit.origin_z_rule;
  // Only z_max: from the geometry's lowest point minus the margin (-0.05) to 0.35.
  r.z_min.reset();
  r.z_max = 0.35;
  EXPECT_EQ(fitGrid(model, r, 0.0, DEFAULT_MAX_CELLS).spec, makeSpec(0.0, -0.5, 0.1, 0.1, 10, 9, 3, 2));
  // A requested origin_z is kept and the grid grows to it: [-0.05, 0.85] from 0.5 is 6 below, 4 above.
  r = request(0.1, 0.05);
  r.origin_z = 0.5;
  EXPECT_EQ(fitGrid(model, r, 0.0, DEFAULT_MAX_CELLS).spec, makeSpec(0.0, -0.5, 0.5, 0.1, 10, 9, 4, 6));
  r.origin_z = 3.0;
  EXPECT_EQ(fitGrid(model, r, 0.0, DEFAULT_MAX_CELLS).spec, makeSpec(0.0, -0.5, 3.0, 0.1, 10, 9, 0, 31));
}

TEST(GridFitting, RefusalsNameTheFieldAndTheReason)
{
  const LoadedModel model = boxModel(BOX_LO, BOX_HI);
  GridFitRequest r = request(0.0, 0.1);
  EXPECT_NE(fitError(model, r).find("grid_size = 0: must be greater than 0"), std::string::npos) << fitError(model, r);
  r = request(0.1, -0.5);
  EXPECT_NE(fitError(model, r).find("margin = -0.5"), std::string::npos);
  r = request(0.1, 0.0);
  r.z_min = 1.0;
  r.z_max = 0.5;
  EXPECT_NE(fitError(model, r).find("z_max = 0.5: must not be below z_min = 1"), std::string::npos);
  r.z_max.reset();
  EXPECT_NE(fitError(model, r).find("z_min = 1 leaves no z range: the top is 0.8"), std::string::npos)
      << fitError(model, r);
  r = request(0.05, 0.0);
  r.origin_z = 0.02;
  EXPECT_NE(fitError(model, r).find("origin_z = 0.02 is not a multiple of grid_size 0.05 (the nearest are 0 and 0.05)"),
            std::string::npos)
      << fitError(model, r);
  LoadedModel planes_only;
  addFloor(planes_only, 0.0);
  EXPECT_NE(fitError(planes_only, request(0.1, 0.0)).find("no finite geometry (1 infinite plane(s)"),
            std::string::npos);
}

TEST(GridFitting, AbsurdCellsAndDistancesAreRefusedNamingTheField)
{
  // fit_grid {grid_size: 1e300} fitted one 1e300 m cell, whose float32 map resolution is inf.
  const LoadedModel model = boxModel(BOX_LO, BOX_HI);
  const std::string huge = fitError(model, request(1e300, 0.0));
  EXPECT_EQ(huge.rfind("cannot fit a grid: grid_size = 1.0000000000000001e+300: must be from 1e-9 to 1e9 m", 0), 0u)
      << huge;
  EXPECT_NE(
      fitError(model, request(1e-300, 0.0)).find("grid_size = " + formatFullPrecision(1e-300) + ": must be from 1e-9"),
      std::string::npos);
  EXPECT_NE(fitError(model, request(0.1, 1e300)).find("margin = 1.0000000000000001e+300: must be at most 1000000000 m"),
            std::string::npos)
      << fitError(model, request(0.1, 1e300));
  GridFitRequest r = request(0.1, 0.0);
  r.z_min = -1e300;
  EXPECT_NE(fitError(model, r).find("z_min = -1.0000000000000001e+300: must be within +-1000000000 m"),
            std::string::npos)
      << fitError(model, r);
  r = request(0.1, 0.0);
  r.origin_z = 2e9;
  EXPECT_NE(fitError(model, r).find("origin_z = 2000000000: must be within +-1000000000 m"), std::string::npos)
      << fitError(model, r);
  // The borders themselves are accepted.
  r = request(MAX_GRID_SIZE_M, MAX_FIT_DISTANCE_M);
  r.z_min = -MAX_FIT_DISTANCE_M;
  r.z_max = MAX_FIT_DISTANCE_M;
  EXPECT_NO_THROW(r.validate());
  EXPECT_NO_THROW(request(MIN_GRID_SIZE_M, 0.0).validate());
  EXPECT_THROW(request(std::nextafter(MAX_GRID_SIZE_M, 2e9), 0.0).validate(), GridSpecError);
  EXPECT_THROW(request(std::nextafter(MIN_GRID_SIZE_M, 0.0), 0.0).validate(), GridSpecError);
}

TEST(GridFitting, TooFineACellNamesTheCountAndTheFinestThatFits)
{
  // The unit cube at 0.05 m: 20 x 20 x 20 = 8000 cells. At 0.1 m exactly 1000; anything finer
  // needs 11 per side (1331), so 0.1 is the finest cell for max_cells = 1000.
  const LoadedModel cube = boxModel({ 0.0, 0.0, 0.0 }, { 1.0, 1.0, 1.0 });
  const std::string message = fitError(cube, request(0.05, 0.0), 0.0, 1000);
  EXPECT_NE(message.find("needs 20 x 20 x 20 = 8000 cells, more than max_cells = 1000"), std::string::npos) << message;
  EXPECT_NE(message.find("the finest grid_size that fits is 0.1 (10 x 10 x 10 = 1000 cells)"), std::string::npos)
      << message;
  EXPECT_EQ(fitGrid(cube, request(0.1, 0.0), 0.0, 1000).spec.cellCount(), 1000u);
  EXPECT_THROW(fitGrid(cube, request(0.0999, 0.0), 0.0, 1000), GridSpecError);

  // 4000 m along x at 0.1 m is 40000 columns, over int16; 4000 / 32767 = 0.12207..., so the
  // finest 3-digit cell is 0.123 (32521 columns); 0.122 needs 32787.
  const LoadedModel long_box = boxModel({ 0.0, 0.0, 0.0 }, { 4000.0, 1.0, 1.0 });
  const std::string wide = fitError(long_box, request(0.1, 0.0));
  EXPECT_NE(wide.find("grid_number_x would be 40000, more than SetGrid's int16 allows (32767)"), std::string::npos)
      << wide;
  EXPECT_NE(wide.find("the finest grid_size that fits is 0.123 (32521 x 9 x 9"), std::string::npos) << wide;
  EXPECT_NE(wide.find("The finite geometry spans x [0, 4000] y [0, 1] z [0, 1] m; if a model far from the rest "
                      "stretches it, leave that model out with exclude_models, or fit a band of heights with "
                      "z_min / z_max"),
            std::string::npos)
      << wide;
  EXPECT_THROW(fitGrid(long_box, request(0.122, 0.0), 0.0, DEFAULT_MAX_CELLS), GridSpecError);

  // With origin_z 1 the cell must divide it: 1 / 10 = 0.1 fits, 1 / 11 does not.
  GridFitRequest on_origin = request(0.05, 0.0);
  on_origin.origin_z = 1.0;
  const std::string divided = fitError(cube, on_origin, 0.0, 1000);
  EXPECT_NE(divided.find("the finest grid_size that fits is 0.1 (10 x 10 x 10"), std::string::npos) << divided;
}

TEST(GridFitting, FixtureWorldWithoutTheRobot)
{
  ModelLoadOptions options;
  options.exclude_models = { "robot" };
  const LoadedModel world = loadModel(fitFile("room.world"), ModelPlacement(), options);
  // Finite geometry x [-2.125, 3], y [-2.125, 2.125], z [0, 1]; margin 0.25, g 0.25:
  // x [-2.375, 3.25] -> -2.5 and 23; y [-2.375, 2.375] -> -2.5 and 20; z [-0.25, 1.25] with the
  // floor at 0 and no clearance: origin_z 0.25, 2 layers below, 4 above.
  FittedGrid fit = fitGrid(world, request(0.25, 0.25), 0.0, DEFAULT_MAX_CELLS);
  EXPECT_EQ(fit.spec, makeSpec(-2.5, -2.5, 0.25, 0.25, 23, 20, 4, 2)) << fit.spec.toString();
  EXPECT_TRUE(fit.geometry.isApprox(
      Eigen::AlignedBox3d(Eigen::Vector3d(-2.125, -2.125, 0), Eigen::Vector3d(3, 2.125, 1)), 0.0));
  // The robot (z up to 1.5) counts when it is not excluded: 6 layers above origin_z.
  const LoadedModel with_robot = loadModel(fitFile("room.world"));
  fit = fitGrid(with_robot, request(0.25, 0.25), 0.0, DEFAULT_MAX_CELLS);
  EXPECT_EQ(fit.spec, makeSpec(-2.5, -2.5, 0.25, 0.25, 23, 20, 6, 2)) << fit.spec.toString();

  // Nothing is cut off: the same lattice two cells wider on every side has no more occupied
  // cells (the floor plane left out, since it grows with the grid; with a margin, since a face on
  // the grid's border also touches the cells beyond it).
  LoadedModel finite = world;
  finite.planes.clear();
  fit = fitGrid(finite, request(0.25, 0.25), 0.0, DEFAULT_MAX_CELLS);
  const GridSpec& s = fit.spec;
  const GridSpec wider = makeSpec(s.origin_x - 0.5, s.origin_y - 0.5, s.origin_z, 0.25, s.nx() + 4, s.ny() + 4,
                                  s.grid_number_z_hi + 2, s.grid_number_z_lo + 2);
  const BuiltMaps fitted = buildMaps(finite.mesh, s, BuildOptions());
  const BuiltMaps larger = buildMaps(finite.mesh, wider, BuildOptions());
  EXPECT_GT(fitted.occupied_3d, 0u);
  EXPECT_EQ(fitted.occupied_3d, larger.occupied_3d);
}

TEST(GridFitting, FixtureMesh)
{
  // duct.obj: x [0, 1], y [-0.125, 0.125], z [0.5, 0.75]; no ground plane, so origin_z is the bottom.
  const LoadedModel duct = loadModel(fitFile("duct.obj"));
  EXPECT_EQ(fitGrid(duct, request(0.25, 0.0), 0.0, DEFAULT_MAX_CELLS).spec,
            makeSpec(0.0, -0.25, 0.5, 0.25, 4, 2, 1, 0));
  // Placed by model_pose (+0.1 in x): x [0.1, 1.1] -> origin 0, 5 columns.
  ModelPlacement moved;
  moved.pose[0] = 0.1;
  EXPECT_EQ(fitGrid(loadModel(fitFile("duct.obj"), moved), request(0.25, 0.0), 0.0, DEFAULT_MAX_CELLS).spec,
            makeSpec(0.0, -0.25, 0.5, 0.25, 5, 2, 1, 0));
}

}  // namespace
}  // namespace map_builder::core
