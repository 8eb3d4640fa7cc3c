#include "cases.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <sstream>

#include "map_builder/loaders/model_loader.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"

namespace map_builder::bench
{
namespace fs = std::filesystem;
namespace mb = map_builder::core;

void progress(const std::string& text)
{
  std::cerr << "[bench] " << text << std::endl;
}

// ------------------------------------------------------------------------------------------ house

/// Adds a box as 12+ triangles: every face split into near-square pieces of at most `max_edge`,
/// as a mesh exported from a modelling tool would be, so triangles stay small and many.
namespace
{
void addBox(mb::TriangleMesh& mesh, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double max_edge)
{
  for (int a = 0; a < 3; ++a)
  {
    const int u = (a + 1) % 3, v = (a + 2) % 3;
    const int nu = std::max(1, int(std::ceil((hi[u] - lo[u]) / max_edge - 1e-9)));
    const int nv = std::max(1, int(std::ceil((hi[v] - lo[v]) / max_edge - 1e-9)));
    for (int side = 0; side < 2; ++side)
    {
      auto point = [&](int iu, int iv)
      {
        Eigen::Vector3d p;
        p[a] = side ? hi[a] : lo[a];
        p[u] = lo[u] + (hi[u] - lo[u]) * double(iu) / double(nu);
        p[v] = lo[v] + (hi[v] - lo[v]) * double(iv) / double(nv);
        return p;
      };
      for (int iu = 0; iu < nu; ++iu)
      {
        for (int iv = 0; iv < nv; ++iv)
        {
          const Eigen::Vector3d p00 = point(iu, iv), p10 = point(iu + 1, iv), p11 = point(iu + 1, iv + 1),
                                p01 = point(iu, iv + 1);
          // Outward normals: u x v points along +a.
          if (side)
          {
            mesh.triangles.push_back({ p00, p10, p11 });
            mesh.triangles.push_back({ p00, p11, p01 });
          }
          else
          {
            mesh.triangles.push_back({ p00, p11, p10 });
            mesh.triangles.push_back({ p00, p01, p11 });
          }
        }
      }
    }
  }
}

}  // namespace

mb::TriangleMesh makeHouse()
{
  constexpr double SIZE = 20.0, HEIGHT = 3.0, SLAB = 0.1, OUTER = 0.2, INNER = 0.1, INNER_TOP = 2.7;
  constexpr double DOOR_HALF_WIDTH = 0.45, DOOR_TOP = SLAB + 2.1, MAX_EDGE = 0.6;
  mb::TriangleMesh mesh;
  auto box = [&](double x0, double y0, double z0, double x1, double y1, double z1)
  { addBox(mesh, Eigen::Vector3d(x0, y0, z0), Eigen::Vector3d(x1, y1, z1), MAX_EDGE); };
  // A wall along x (axis 0) or y (axis 1) from `from` to `to`, `across` its centre line, with a door
  // centred at `door` unless door is NaN.
  auto wall = [&](int axis, double across, double thickness, double from, double to, double top, double door)
  {
    auto piece = [&](double a0, double a1, double z0, double z1)
    {
      if (axis == 0)
      {
        box(a0, across - thickness / 2, z0, a1, across + thickness / 2, z1);
      }
      else
      {
        box(across - thickness / 2, a0, z0, across + thickness / 2, a1, z1);
      }
    };
    if (std::isnan(door))
    {
      piece(from, to, SLAB, top);
      return;
    }
    piece(from, door - DOOR_HALF_WIDTH, SLAB, top);
    piece(door + DOOR_HALF_WIDTH, to, SLAB, top);
    piece(door - DOOR_HALF_WIDTH, door + DOOR_HALF_WIDTH, DOOR_TOP, top);
  };
  const double none = std::nan("");

  box(0, 0, 0, SIZE, SIZE, SLAB);
  wall(0, OUTER / 2, OUTER, 0, SIZE, HEIGHT, 2.5);  // south, entrance
  wall(0, SIZE - OUTER / 2, OUTER, 0, SIZE, HEIGHT, none);
  wall(1, OUTER / 2, OUTER, OUTER, SIZE - OUTER, HEIGHT, none);
  wall(1, SIZE - OUTER / 2, OUTER, OUTER, SIZE - OUTER, HEIGHT, none);

  const std::vector<double> xs = { OUTER, 5.0, 10.0, 15.0, SIZE - OUTER };
  const std::vector<double> ys = { OUTER, 7.0, 13.0, SIZE - OUTER };
  for (std::size_t r = 1; r + 1 < ys.size(); ++r)
  {
    for (std::size_t s = 0; s + 1 < xs.size(); ++s)
    {
      wall(0, ys[r], INNER, xs[s], xs[s + 1], INNER_TOP, 0.5 * (xs[s] + xs[s + 1]));
    }
  }
  for (std::size_t c = 1; c + 1 < xs.size(); ++c)
  {
    for (std::size_t s = 0; s + 1 < ys.size(); ++s)
    {
      wall(1, xs[c], INNER, ys[s], ys[s + 1], INNER_TOP, 0.5 * (ys[s] + ys[s + 1]));
    }
  }

  std::uint32_t lcg = 12345u;
  auto jitter = [&](double amplitude)
  {
    lcg = lcg * 1664525u + 1013904223u;
    return amplitude * (double(lcg >> 8) / double(1u << 24) - 0.5);
  };
  for (std::size_t r = 0; r + 1 < ys.size(); ++r)
  {
    for (std::size_t c = 0; c + 1 < xs.size(); ++c)
    {
      const double x0 = xs[c] + 0.1, x1 = xs[c + 1] - 0.1, y0 = ys[r] + 0.1, y1 = ys[r + 1] - 0.1;
      const double cx = 0.5 * (x0 + x1) + jitter(0.6), cy = 0.5 * (y0 + y1) + jitter(0.6);
      // Table: top and four legs.
      box(cx - 0.7, cy - 0.4, SLAB + 0.72, cx + 0.7, cy + 0.4, SLAB + 0.76);
      for (double lx : { cx - 0.65, cx + 0.6 })
      {
        for (double ly : { cy - 0.35, cy + 0.3 })
        {
          box(lx, ly, SLAB, lx + 0.05, ly + 0.05, SLAB + 0.72);
        }
      }
      // Two chairs: seat, back, four legs.
      for (double side : { -1.0, 1.0 })
      {
        const double sx = cx + side * 0.2 + jitter(0.2), sy = cy + side * 0.75;
        box(sx - 0.22, sy - 0.22, SLAB + 0.45, sx + 0.22, sy + 0.22, SLAB + 0.49);
        const double by = sy + side * 0.2;
        box(sx - 0.22, by - 0.02, SLAB + 0.49, sx + 0.22, by + 0.02, SLAB + 0.95);
        for (double lx : { sx - 0.2, sx + 0.17 })
        {
          for (double ly : { sy - 0.2, sy + 0.17 })
          {
            box(lx, ly, SLAB, lx + 0.03, ly + 0.03, SLAB + 0.45);
          }
        }
      }
      // A shelf against the room's north wall and a bed or sofa against its west wall.
      const double shelf_x = x0 + 0.3 + std::abs(jitter(1.0));
      box(shelf_x, y1 - 0.35, SLAB, shelf_x + 1.2, y1, SLAB + 1.9);
      const double bed_y = y0 + 0.3 + std::abs(jitter(1.0));
      box(x0, bed_y, SLAB, x0 + 0.9, bed_y + 2.0, SLAB + 0.5);
    }
  }
  return mesh;
}

// ------------------------------------------------------------------------------------------ cases

mb::GridSpec genericGrid(const Eigen::AlignedBox3d& bounds, double g)
{
  int count[3];
  double lower[3];
  for (int a = 0; a < 3; ++a)
  {
    lower[a] = (std::floor(bounds.min()[a] / g) - 2.0 + LATTICE_SHIFT[a]) * g;
    const double cells = std::ceil((bounds.max()[a] + g - lower[a]) / g);
    if (!(cells <= 32767.0))
    {
      std::ostringstream msg;
      msg << "the model spans " << bounds.max()[a] - bounds.min()[a] << " m along "
          << "xyz"[a] << ": " << cells << " cells of " << g << " m, more than a grid side holds (32767)";
      throw mb::GridSpecError(msg.str());
    }
    count[a] = int(cells);
  }
  mb::GridSpec spec;
  spec.grid_size = g;
  spec.origin_x = lower[0];
  spec.origin_y = lower[1];
  const double bottom_cells = std::floor(bounds.min()[2] / g) - 2.0;
  const int lo = std::clamp(int(-bottom_cells), 0, count[2] - 1);
  spec.origin_z = (bottom_cells + LATTICE_SHIFT[2] + double(lo)) * g;
  spec.grid_number_x = std::int16_t(count[0]);
  spec.grid_number_y = std::int16_t(count[1]);
  spec.grid_number_z_lo = std::int16_t(lo);
  spec.grid_number_z_hi = std::int16_t(count[2] - lo);
  return spec;
}

std::string formatCell(double g)
{
  return core::formatFixed(g, g < 0.01 ? 3 : 2);
}

// ------------------------------------------------------------------------------------------ terrain

namespace
{
/// The rolling ground's height at (x, y) [m]: three long waves, 0 to 5 m.
double groundHeight(double x, double y)
{
  constexpr double TWO_PI = 6.283185307179586;
  return 2.5 + 1.4 * std::sin(TWO_PI * x / 97.0) * std::cos(TWO_PI * y / 131.0) +
         0.8 * std::sin(TWO_PI * (x + y) / 53.0) + 0.3 * std::cos(TWO_PI * (x - 2.0 * y) / 29.0);
}

/// A square pyramid: base centred at (cx, cy, z0) with half-width `half`, apex `height` above it.
void addPyramid(mb::TriangleMesh& mesh, double cx, double cy, double z0, double half, double height)
{
  const Eigen::Vector3d apex(cx, cy, z0 + height);
  const Eigen::Vector3d c[4] = { { cx - half, cy - half, z0 },
                                 { cx + half, cy - half, z0 },
                                 { cx + half, cy + half, z0 },
                                 { cx - half, cy + half, z0 } };
  for (int s = 0; s < 4; ++s)
    mesh.triangles.push_back({ c[s], c[(s + 1) % 4], apex });
  mesh.triangles.push_back({ c[0], c[2], c[1] });
  mesh.triangles.push_back({ c[0], c[3], c[2] });
}
}  // namespace

mb::TriangleMesh makeTerrain()
{
  constexpr double STEP = 2.0;
  mb::TriangleMesh mesh;
  const int n = int(TERRAIN_SIZE_M / STEP);
  auto ground = [&](int a, int b)
  {
    const double x = a * STEP, y = b * STEP;
    return Eigen::Vector3d(x, y, groundHeight(x, y));
  };
  for (int b = 0; b < n; ++b)
    for (int a = 0; a < n; ++a)
    {
      mesh.triangles.push_back({ ground(a, b), ground(a + 1, b), ground(a + 1, b + 1) });
      mesh.triangles.push_back({ ground(a, b), ground(a + 1, b + 1), ground(a, b + 1) });
    }

  std::uint32_t lcg = 2718281u;
  auto uniform = [&](double lo, double hi)
  {
    lcg = lcg * 1664525u + 1013904223u;
    return lo + (hi - lo) * double(lcg >> 8) / double(1u << 24);
  };
  // The lowest ground under a footprint (sampled at the 2 m lattice and the corners).
  auto lowest = [&](double x0, double y0, double x1, double y1)
  {
    double low = groundHeight(x0, y0);
    for (double x = x0; x <= x1 + 1e-9; x += std::min(STEP, x1 - x0))
      for (double y = y0; y <= y1 + 1e-9; y += std::min(STEP, y1 - y0))
        low = std::min(low, groundHeight(x, y));
    return low;
  };
  // Buildings on a 6 x 6 plan of 50 m plots, sunk 0.5 m below the lowest ground they stand on.
  for (int row = 0; row < 6; ++row)
    for (int col = 0; col < 6; ++col)
    {
      const double w = uniform(8.0, 25.0), d = uniform(8.0, 25.0), h = uniform(4.0, 18.0);
      const double x0 = col * 50.0 + uniform(3.0, 47.0 - w), y0 = row * 50.0 + uniform(3.0, 47.0 - d);
      const double base = lowest(x0, y0, x0 + w, y0 + d) - 0.5;
      addBox(mesh, Eigen::Vector3d(x0, y0, base), Eigen::Vector3d(x0 + w, y0 + d, base + 0.5 + h), 4.0);
    }
  // Trees: a 0.4 m trunk 2.5 to 4 m high and a pyramid crown.
  for (int t = 0; t < 400; ++t)
  {
    const double x = uniform(2.0, TERRAIN_SIZE_M - 2.0), y = uniform(2.0, TERRAIN_SIZE_M - 2.0);
    const double base = groundHeight(x, y) - 0.3, trunk = uniform(2.5, 4.0);
    addBox(mesh, Eigen::Vector3d(x - 0.2, y - 0.2, base), Eigen::Vector3d(x + 0.2, y + 0.2, base + 0.3 + trunk), 10.0);
    addPyramid(mesh, x, y, base + 0.3 + trunk - 0.5, uniform(1.2, 2.5), uniform(3.0, 6.0));
  }
  return mesh;
}

mb::GridSpec terrainGrid(const mb::TriangleMesh& terrain, double g)
{
  // The square and the lowest ground; genericGrid() adds two cells below and at least one above.
  const Eigen::AlignedBox3d bounds = terrain.bounds();
  Eigen::AlignedBox3d box(
      bounds.min(), Eigen::Vector3d(bounds.max().x(), bounds.max().y(), bounds.min().z() + TERRAIN_AIR_M - 3.0 * g));
  return genericGrid(box, g);
}

mb::TriangleMesh loadSource(const std::string& source)
{
  if (source == HOUSE_SOURCE)
    return makeHouse();
  if (source == TERRAIN_SOURCE)
    return makeTerrain();
  return mb::loadModel(source).mesh;
}

// ------------------------------------------------------------------------------------------ selection

bool isRepo(const std::string& dir)
{
  std::error_code error;
  return fs::is_regular_file(fs::path(dir) / SAMPLE_WORLD, error);
}

std::string findRepo(const std::string& given)
{
  if (!given.empty())
  {
    return given;
  }
  std::vector<fs::path> candidates;
  if (const char* env = std::getenv("MAP_BUILDER_REPO"))
  {
    if (*env)
    {
      return env;
    }
  }
#ifdef MAP_BUILDER_SOURCE_DIR
  candidates.push_back(MAP_BUILDER_SOURCE_DIR);
#endif
  std::error_code error;
  candidates.push_back(fs::current_path(error));
  for (fs::path dir = fs::read_symlink("/proc/self/exe", error).parent_path(); !dir.empty(); dir = dir.parent_path())
  {
    // A CMake build folder anywhere names its source folder in its cache.
    std::ifstream cache(dir / "CMakeCache.txt");
    const std::string key = "CMAKE_HOME_DIRECTORY:INTERNAL=";
    for (std::string line; std::getline(cache, line);)
    {
      if (line.compare(0, key.size(), key) == 0)
      {
        candidates.push_back(line.substr(key.size()));
      }
    }
    candidates.push_back(dir);
    candidates.push_back(dir / "src" / "map_builder");
    if (dir == dir.root_path())
    {
      break;
    }
  }
  for (const fs::path& dir : candidates)
  {
    if (isRepo(dir.string()))
    {
      return dir.string();
    }
  }
  return ".";
}

namespace
{
std::shared_ptr<const mb::TriangleMesh> loadMesh(const std::string& source, std::string& error)
{
  try
  {
    return std::make_shared<const mb::TriangleMesh>(loadSource(source));
  }
  catch (const std::exception& e)
  {
    error = e.what();
    return nullptr;
  }
}

/// The cases of one model at each cell size; `max_cells` 0: no limit (the large cases asked for by name).
void addCases(std::vector<Case>& cases, const std::string& source, const std::string& model, bool sample_world,
              bool default_case, const std::vector<double>& cells, std::uint64_t max_cells)
{
  std::string error;
  const std::shared_ptr<const mb::TriangleMesh> mesh = loadMesh(source, error);
  if (!mesh)
  {
    progress("skipping " + source + ": " + error);
    Case skipped;
    skipped.id = model;
    skipped.model = model;
    skipped.source = source;
    skipped.unusable = "does not load: " + error;
    cases.push_back(skipped);
    return;
  }
  for (double g : cells)
  {
    Case c;
    c.id = model + "@" + formatCell(g);
    c.model = model;
    c.source = source;
    c.sample_world = sample_world;
    c.default_case = default_case;
    c.mesh = mesh;
    c.cell_m = g;
    try
    {
      c.spec = source == TERRAIN_SOURCE ? terrainGrid(*mesh, g) : genericGrid(mesh->bounds(), g);
      c.spec.validate(max_cells ? max_cells : std::numeric_limits<std::uint64_t>::max());
      c.cells = c.spec.cellCount();
    }
    catch (const mb::MapBuilderError& e)
    {
      c.unusable = std::string("grid not usable: ") + e.what();
    }
    cases.push_back(c);
  }
}
}  // namespace

std::vector<Case> selectCases(const CaseSelection& settings)
{
  std::vector<Case> cases;
  const std::vector<double> cells = !settings.cell_sizes.empty() ? settings.cell_sizes
                                    : settings.quick             ? std::vector<double>{ 0.10, 0.05 }
                                                                 : DEFAULT_CELL_SIZES;
  if (!settings.models.empty())
  {
    for (const std::string& model : settings.models)
    {
      const bool sample = fs::path(model).filename() == fs::path(SAMPLE_WORLD).filename();
      addCases(cases, model, mb::modelNameFromPath(model), sample, false, cells, settings.max_cells);
    }
  }
  else
  {
    const fs::path repo(settings.repo);
    addCases(cases, (repo / SAMPLE_WORLD).string(), mb::modelNameFromPath(SAMPLE_WORLD), true, true, cells,
             settings.max_cells);
    std::vector<fs::path> fixtures;
    std::error_code error;
    for (const fs::directory_entry& entry : fs::directory_iterator(repo / FIXTURE_DIR, error))
    {
      if (entry.is_regular_file())
      {
        fixtures.push_back(entry.path());
      }
    }
    std::sort(fixtures.begin(), fixtures.end());
    int loaded = 0;
    for (const fs::path& fixture : fixtures)
    {
      if (settings.quick && loaded >= 2)
      {
        break;
      }
      std::string load_error;
      if (!loadMesh(fixture.string(), load_error))
      {
        progress("skipping fixture " + fixture.filename().string() + " (it does not load: " + load_error + ")");
        continue;
      }
      ++loaded;
      addCases(cases, fixture.string(), fixture.filename().string(), false, true,
               settings.quick ? std::vector<double>{ 0.10 } : cells, settings.max_cells);
    }
  }
  if (settings.house)
  {
    addCases(cases, HOUSE_SOURCE, HOUSE_SOURCE, false, true, HOUSE_CELL_SIZES, 0);
  }
  if (settings.terrain)
  {
    addCases(cases, TERRAIN_SOURCE, TERRAIN_SOURCE, false, true, { TERRAIN_CELL_M }, 0);
  }
  return cases;
}

}  // namespace map_builder::bench
