// SDF <heightmap> terrains: sampling, triangles and placement as Gazebo 11 builds its collision
// terrain (the rules and their Gazebo sources are listed in heightmap.h).

#include "loaders/gazebo/internal/heightmap.h"

#include <algorithm>
#include <cmath>
#include <new>
#include <sstream>

#include "loaders/internal/loaders_internal.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
std::string vector3(const Eigen::Vector3d& v)
{
  return "(" + number(v.x()) + ", " + number(v.y()) + ", " + number(v.z()) + ")";
}

void checkParams(const HeightmapParams& params)
{
  if (!params.size.allFinite() || params.size.x() <= 0.0 || params.size.y() <= 0.0 || params.size.z() < 0.0)
    throw HeightmapError("size " + vector3(params.size) +
                         " must be finite, > 0 along x and y and >= 0 along z (Gazebo 11 inverts a terrain with a "
                         "negative z size, and its ODE bounds then leave it without collision)");
  if (!params.pos.allFinite())
    throw HeightmapError("pos " + vector3(params.pos) + " is not finite");
  if (params.sampling == 0 || (params.sampling & (params.sampling - 1)) != 0)
    throw HeightmapError("sampling " + std::to_string(params.sampling) + " is not a power of 2");
}

void addQuad(TriangleMesh& mesh, const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
             const Eigen::Vector3d& d)
{
  mesh.triangles.push_back({ a, b, c });
  mesh.triangles.push_back({ a, c, d });
}
}  // namespace

void checkHeightmapImageSize(const std::string& file, unsigned long width, unsigned long height)
{
  if (width > unsigned(MAX_HEIGHTMAP_SAMPLES) || height > unsigned(MAX_HEIGHTMAP_SAMPLES))
    throw HeightmapError("the image '" + file + "' declares " + std::to_string(width) + " x " + std::to_string(height) +
                         " pixels in its header, more than the " + std::to_string(MAX_HEIGHTMAP_SAMPLES) +
                         " per side map_builder builds (Gazebo's heightmaps are 2^n + 1 pixels square, "
                         "typically at most 1025 or 2049); its pixels are not decoded");
}

namespace
{
HeightmapRaster readRaster(const HeightmapParams& params)
{
  const HeightmapProbe probe = probeHeightmap(params.file);
  if (!probe.image)
    return readHeightmapDem(params.file);
  // The image's size from its header (GDAL reads no pixel to open it), before FreeImage decodes it.
  checkHeightmapImageSize(params.file, probe.width, probe.height);
  return readHeightmapImage(params.file);
}
}  // namespace

HeightmapGrid loadHeightmapGrid(const HeightmapParams& params)
{
  checkParams(params);
  // Before GDAL opens it to tell an image from a DEM; a HeightmapError, which the SDF loader
  // places in its world, model and collision.
  if (const std::string reason = notARegularFile(params.file); !reason.empty())
    throw HeightmapError("'" + params.file + "': " + reason);
  HeightmapRaster raster;
  try
  {
    raster = readRaster(params);
  }
  catch (const std::bad_alloc&)
  {
    throw HeightmapError("ran out of memory while reading the heightmap '" + params.file + "' (std::bad_alloc)");
  }

  HeightmapGrid grid;
  grid.source = raster.source;
  // HeightmapShape::LoadTerrainFile: a DEM without <size> takes its extent and its elevation range.
  grid.size = raster.is_dem && !params.size_given
                  ? Eigen::Vector3d(raster.extent.x(), raster.extent.y(), raster.max_elevation - raster.min_elevation)
                  : params.size;
  if (!grid.size.allFinite() || grid.size.x() <= 0.0 || grid.size.y() <= 0.0)
    throw HeightmapError("the DEM's extent " + vector3(grid.size) + " is not a usable terrain size; set <size>");

  const long samples = long(raster.side - 1) * long(params.sampling) + 1;
  if (samples > MAX_HEIGHTMAP_SAMPLES)
    throw HeightmapError(raster.source + " at sampling " + std::to_string(params.sampling) + " gives " +
                         std::to_string(samples) + " x " + std::to_string(samples) + " vertices, more than the " +
                         std::to_string(MAX_HEIGHTMAP_SAMPLES) + " per side map_builder builds");
  const int n = int(samples);
  grid.samples = n;

  // HeightmapShape::Init: the z scale maps the data's range (image: the max colour; DEM: max - min)
  // onto |size.z|; a range within ignition::math::equal's 1e-6 of 0 gives scale 1.
  const double range = raster.is_dem ? raster.max_elevation - raster.min_elevation : raster.max_elevation;
  const double scale_z = std::fabs(range) <= 1e-6 ? 1.0 : std::fabs(grid.size.z()) / range;

  // ImageHeightmap::FillHeightMap / Dem::FillHeightMap: bilinear in the raster, in the float and
  // double steps Gazebo computes them in, so the vertices are bit for bit Gazebo's.
  const int side = raster.side;
  const double s = double(params.sampling);
  grid.heights.resize(std::size_t(n) * std::size_t(n));
  for (int y = 0; y < n; ++y)
  {
    const double yf = y / s;
    const int y1 = int(std::floor(yf));
    const int y2 = std::min(int(std::ceil(yf)), side - 1);
    const double dy = yf - y1;
    for (int x = 0; x < n; ++x)
    {
      const double xf = x / s;
      const int x1 = int(std::floor(xf));
      const int x2 = std::min(int(std::ceil(xf)), side - 1);
      const double dx = xf - x1;
      const double px1 = raster.values[std::size_t(y1) * side + x1];
      const double px2 = raster.values[std::size_t(y1) * side + x2];
      const float h1 = float(px1 - ((px1 - px2) * dx));
      const double px3 = raster.values[std::size_t(y2) * side + x1];
      const double px4 = raster.values[std::size_t(y2) * side + x2];
      const float h2 = float(px3 - ((px3 - px4) * dx));
      const float h1_minus_h2 = h1 - h2;
      float h = float((double(h1) - double(h1_minus_h2) * dy) * scale_z);
      // Dem::FillHeightMap: "Convert to 0 if a NODATA value is found".
      if (raster.is_dem && h < 0.0f)
        h = 0.0f;
      grid.heights[std::size_t(y) * std::size_t(n) + std::size_t(x)] = h;
    }
  }
  return grid;
}

double heightmapBase(double offset_z)
{
  return offset_z - HEIGHTMAP_THICKNESS;
}

TriangleMesh heightmapSolid(const HeightmapGrid& grid, double offset_z)
{
  const int n = grid.samples;
  const double width = grid.size.x(), depth = grid.size.y();
  // ODE's heightfield (heightfield.cpp, dxHeightfieldData::SetData): sample spacing size / (N - 1),
  // centred on the origin; its local z axis (image rows) becomes -y after Gazebo's +90 deg roll.
  const double dx = width / (n - 1), dy = depth / (n - 1);
  auto vertex = [&](int col, int row)
  { return Eigen::Vector3d(col * dx - width / 2.0, depth / 2.0 - row * dy, double(grid.height(col, row)) + offset_z); };
  const double base = heightmapBase(offset_z);
  auto below = [base](Eigen::Vector3d v)
  {
    v.z() = base;
    return v;
  };

  TriangleMesh mesh;
  mesh.triangles.reserve(std::size_t(2) * (n - 1) * (n - 1) + std::size_t(8) * (n - 1) + 2);
  for (int row = 0; row + 1 < n; ++row)
  {
    for (int col = 0; col + 1 < n; ++col)
    {
      // dCollideHeightfield's cell A B / C D (A = (col, row), B = col + 1, C = row + 1): triangles
      // ABC and DBC, both sharing the diagonal B-C from the cell's (+x, +y) to its (-x, -y) corner.
      const Eigen::Vector3d a = vertex(col, row), b = vertex(col + 1, row);
      const Eigen::Vector3d c = vertex(col, row + 1), d = vertex(col + 1, row + 1);
      mesh.triangles.push_back({ a, c, b });
      mesh.triangles.push_back({ d, b, c });
    }
  }
  for (int k = 0; k + 1 < n; ++k)
  {
    const Eigen::Vector3d walls[4][2] = { { vertex(k, 0), vertex(k + 1, 0) },
                                          { vertex(k + 1, n - 1), vertex(k, n - 1) },
                                          { vertex(0, k + 1), vertex(0, k) },
                                          { vertex(n - 1, k), vertex(n - 1, k + 1) } };
    for (const auto& edge : walls)
      addQuad(mesh, below(edge[0]), below(edge[1]), edge[1], edge[0]);
  }
  addQuad(mesh, below(vertex(0, 0)), below(vertex(0, n - 1)), below(vertex(n - 1, n - 1)), below(vertex(n - 1, 0)));
  return mesh;
}

TriangleMesh placedHeightmap(const HeightmapParams& params, const Eigen::Affine3d& pose, bool collision,
                             std::vector<std::string>& notes)
{
  TriangleMesh solid = heightmapSolid(loadHeightmapGrid(params), params.pos.z());
  Eigen::Affine3d placement = Eigen::Affine3d::Identity();
  if (collision)
  {
    // ODEHeightmapShape::Init sets only the geom's quaternion (world rotation of the collision
    // times the roll that makes z up) and registers the geom as not placeable, so its position
    // stays at the origin; <pos> z is the heightfield's vertical offset, <pos> x y are unused.
    placement.linear() = pose.linear();
    if (!pose.translation().isZero(0.0))
      notes.push_back("the translation " + vector3(pose.translation()) +
                      " of its pose is ignored, as Gazebo 11 simulates heightmap collisions at the world origin "
                      "(moved only by <pos> z)");
    if (params.pos.x() != 0.0 || params.pos.y() != 0.0)
      notes.push_back("<pos> x y (" + number(params.pos.x()) + ", " + number(params.pos.y()) +
                      ") is ignored, as in Gazebo 11's physics (only its renderer shifts the terrain by them)");
  }
  else
  {
    // Gazebo's renderer (rendering/Heightmap.cc) puts the terrain at <pos> in the world frame.
    placement.translation() = Eigen::Vector3d(params.pos.x(), params.pos.y(), 0.0);
    if (!pose.matrix().isIdentity(0.0))
      notes.push_back("its pose is ignored, as Gazebo 11 draws heightmaps at <pos> in the world frame");
  }
  if (!placement.matrix().isIdentity(0.0))
    solid.transform(placement);
  return solid;
}

}  // namespace detail
}  // namespace map_builder::core
