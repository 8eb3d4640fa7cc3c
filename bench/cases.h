#pragma once
// map_builder_bench's cases: the models (files, the synthetic house) and the generic grids they are
// measured on.

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "map_builder/geometry/grid_spec.h"
#include "map_builder/geometry/triangle_mesh.h"

namespace map_builder::bench
{
constexpr const char* SAMPLE_WORLD = "models/EnvSampleWithBumpAndObstacle.wrl";
constexpr const char* FIXTURE_DIR = "test/data";
constexpr const char* HOUSE_SOURCE = "house";
constexpr const char* TERRAIN_SOURCE = "terrain";
const std::vector<double> DEFAULT_CELL_SIZES = { 0.10, 0.05, 0.02 };
/// The house at the cell size the node was first measured at, and at the fine one (155M cells).
const std::vector<double> HOUSE_CELL_SIZES = { 0.05, 0.02 };
constexpr double TERRAIN_CELL_M = 0.1;
/// The terrain's square side and the height of its grid above the lowest ground [m].
constexpr double TERRAIN_SIZE_M = 300.0;
constexpr double TERRAIN_AIR_M = 30.0;
/// The grid origin sits this fraction of a cell off the g lattice (doc/contract.md section 2, generic position).
// Different shifts per axis: with one shift on all three, an edge along x = y through cell
// corners stays on the lattice (the tests use the same generic position).
constexpr double LATTICE_SHIFT[3] = { 0.37, 0.61, 0.23 };
/// Cases above this many cells are skipped (time and memory on a 2-core, 24 GB machine).
constexpr std::uint64_t DEFAULT_MAX_BENCH_CELLS = 60000000;

/// One model on one grid.
struct Case
{
  std::string id;      // "<model>@<g>"
  std::string model;   // the model's name
  std::string source;  // the file loaded, or HOUSE_SOURCE
  bool sample_world = false;
  bool default_case = false;  // part of the default set the targets are stated for
  std::shared_ptr<const core::TriangleMesh> mesh;
  double cell_m = 0.0;
  core::GridSpec spec;
  std::uint64_t cells = 0;
  std::string unusable;  // non-empty: why the case cannot be measured (the model or its grid)
};

/// Which cases a run measures (from the command line).
struct CaseSelection
{
  std::vector<std::string> models;  // empty: the sample world and the fixtures
  std::vector<double> cell_sizes;   // empty: DEFAULT_CELL_SIZES (0.10 0.05 with quick)
  std::string repo;
  bool quick = false;
  bool house = false;
  bool terrain = false;
  std::uint64_t max_cells = DEFAULT_MAX_BENCH_CELLS;
};

/**
 * A synthetic single-storey house, 20 m x 20 m x 3 m: a floor slab, exterior walls with an
 * entrance, interior walls with doors forming 12 rooms, and furniture in each room; about 17k
 * triangles. Deterministic (a fixed LCG places the furniture).
 */
core::TriangleMesh makeHouse();

/**
 * A synthetic outdoor world for field robots and UAVs, TERRAIN_SIZE_M on a side: rolling ground (a
 * height field of a few long waves, 0 to 5 m, as 2 m triangles) with 36 buildings (4 to 18 m high,
 * sunk into the slope) and 400 trees (a trunk and a pyramid crown); about 60k triangles.
 * Deterministic (a fixed LCG places the buildings and trees).
 */
core::TriangleMesh makeTerrain();

/// The terrain's grid at cell size g: its square plus a margin, from just below the lowest ground
/// to TERRAIN_AIR_M above it, origin off the lattice as genericGrid() (at 0.1 m: 2.7G cells).
core::GridSpec terrainGrid(const core::TriangleMesh& terrain, double g);

/// HOUSE_SOURCE's or TERRAIN_SOURCE's mesh, or the model file loaded as the node loads it.
/// @throws what loadModel() throws.
core::TriangleMesh loadSource(const std::string& source);

/**
 * The model's bounds plus at least one cell on every side, with the origin LATTICE_SHIFT[axis]
 * cells off the g lattice. origin_z is the off-lattice plane nearest above z = 0 (so a floor whose top
 * is at z = 0 lies below it, as a robot's grid would be placed).
 * @throws core::GridSpecError when a side needs more than 32767 cells.
 */
core::GridSpec genericGrid(const Eigen::AlignedBox3d& bounds, double g);

/// "0.05", "0.005".
std::string formatCell(double g);

/// Whether `dir` is a map_builder checkout (it holds SAMPLE_WORLD).
bool isRepo(const std::string& dir);

/// --repo, then $MAP_BUILDER_REPO, the compile-time source dir, the current directory, and for each
/// of the executable's parents the source folder its CMakeCache.txt names, itself and its
/// src/map_builder (a catkin workspace).
std::string findRepo(const std::string& given);

/// The cases of `selection`, in the order they are measured; those that cannot be measured say why.
std::vector<Case> selectCases(const CaseSelection& selection);

/// The bench's progress on stderr.
void progress(const std::string& text);

}  // namespace map_builder::bench
