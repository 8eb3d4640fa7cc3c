#pragma once

// Private to src/loaders (and its tests): SDF <heightmap> geometry built as Gazebo 11 builds the
// collision terrain it simulates (ODE, Gazebo's default physics). The rules, each with the Gazebo
// source it follows (gazebosim/gazebo-classic, branch gazebo11):
//
// - Which reader (common/HeightmapDataLoader.cc): GDAL opens the file; a file its PNG or JPEG
//   driver takes is an image, anything else GDAL reads is a DEM.
// - Image pixels (common/Image.cc, common/ImageHeightmap.cc; FreeImage, as Gazebo loads images):
//   the first channel of each pixel in FreeImage's memory order, so grey or palette index for
//   8-bit images, blue for 24/32-bit RGB(A) on little-endian machines, the 16-bit value for 16-bit
//   grey; value / 255 or / 65535. The image must be square with a side of 2^n + 1 (HeightmapShape.cc).
// - Normalisation (HeightmapShape::Init, ImageHeightmap::GetMaxElevation): heights are
//   pixel * size.z / max, where max is the R() of Image::GetMaxColor(): the pixel with the largest
//   R + G + B, each channel put through ignition::math::Color's clamp, which divides values above 1
//   by 255 and leaves 0 and 1 alone. So an 8-bit image whose brightest pixel is 200 is scaled by
//   200 / 255, but one that holds any pixel of value 1 (or 255) is scaled by 1, i.e. 255 / 255.
// - DEMs (common/Dem.cc): one band; padded with zeros to a square of side 2^n + 1 after GDAL's
//   nearest-neighbour resampling that keeps the aspect ratio; min/max elevations skip NODATA;
//   <size> defaults to the raster's extent on the WGS84 sphere (haversine, R = 6371000 m) and
//   max - min; heights are elevation * |size.z| / (max - min), negative ones set to 0.
// - Vertices (HeightmapShape::Init, FillHeightMap): (W - 1) * sampling + 1 per side, bilinear in
//   the pixels (row 0 = the image's top row); <sampling> 2 unless the file sets a power of two.
// - Placement (physics/ode/ODEHeightmapShape.cc and deps/opende/src/heightfield.cpp): an ODE
//   heightfield centred on the origin, size.x along x and size.y along y, vertex (col, row) at
//   x = -size.x / 2 + col * size.x / (N - 1), y = +size.y / 2 - row * size.y / (N - 1): the image's
//   top-right pixel lands at (+x, +y). Its z is height + pos.z.
// - Triangles (heightfield.cpp, dCollideHeightfield): every cell is split along the diagonal from
//   its (+x, +y) corner to its (-x, -y) corner, the same way everywhere.
// - Solid: ODE's heightfield collides everything from the surface down to its lower bound, which
//   Gazebo sets to height 0 minus the 1 m thickness it gives the heightfield, i.e. z = pos.z - 1.
//   The terrain is closed there: side walls along the four borders and a bottom at pos.z - 1.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "map_builder/geometry/triangle_mesh.h"
#include "map_builder/util/errors.h"

namespace map_builder::core
{
namespace detail
{
/// A heightmap that cannot be built; the message is the reason (the caller names the model).
class HeightmapError : public MapBuilderError
{
public:
  using MapBuilderError::MapBuilderError;
};

/// The thickness below height 0 that Gazebo gives ODE's heightfield (dGeomHeightfieldDataBuildSingle) [m].
constexpr double HEIGHTMAP_THICKNESS = 1.0;
/// Vertices per side Gazebo 11's physics samples when <sampling> is not set.
constexpr unsigned int DEFAULT_HEIGHTMAP_SAMPLING = 2;
/// Largest vertex count per side built (a 1025-pixel terrain at sampling 2): 8.4 M surface triangles.
constexpr int MAX_HEIGHTMAP_SAMPLES = 2049;

/// What one <heightmap> element says, lengths in metres.
struct HeightmapParams
{
  std::string file;                       ///< the resolved <uri>
  Eigen::Vector3d size{ 1.0, 1.0, 1.0 };  ///< <size>
  bool size_given = false;                ///< <size> is in the file (a DEM without it takes its own extent)
  Eigen::Vector3d pos{ 0.0, 0.0, 0.0 };   ///< <pos>
  unsigned int sampling = DEFAULT_HEIGHTMAP_SAMPLING;  ///< <sampling>: a power of two
};

/// The vertex heights of a terrain as Gazebo's HeightmapShape::Init computes them (before ODE adds pos.z).
struct HeightmapGrid
{
  int samples = 0;                        ///< N, vertices per side
  Eigen::Vector3d size{ 0.0, 0.0, 0.0 };  ///< extent along x and y, and the z size used [m]
  std::vector<float> heights;             ///< heights[row * N + col] [m]; row 0 holds the image's top row
  std::string source;                     ///< what was read, e.g. "PNG, 8-bit grey, 129 x 129"

  float height(int col, int row) const { return heights[std::size_t(row) * std::size_t(samples) + std::size_t(col)]; }
};

/**
 * Reads `params.file` (image or DEM) and samples it as Gazebo 11 does (rules above).
 * @throws HeightmapError naming the file and the reason: unreadable, not square 2^n + 1, an
 * unsupported pixel type or band count, a DEM without georeference, too many samples.
 */
HeightmapGrid loadHeightmapGrid(const HeightmapParams& params);

/**
 * The closed terrain solid in the heightmap's frame: 2 (N - 1)^2 surface triangles split as ODE
 * splits them, vertex z = height + `offset_z`; 4 side walls of 2 (N - 1) triangles each from the
 * border down to the bottom; the bottom, 2 triangles at heightmapBase(offset_z).
 */
TriangleMesh heightmapSolid(const HeightmapGrid& grid, double offset_z);

/// z of the terrain's bottom: `offset_z` (pos.z, where height 0 lies) minus HEIGHTMAP_THICKNESS [m].
double heightmapBase(double offset_z);

/**
 * The terrain of `params` placed as Gazebo 11 places it. A collision (ODE): centred on the world
 * origin, turned by the rotation of `pose` (the collision's world pose) and shifted by pos.z along
 * the turned z axis; the translation of `pose` and pos.x, pos.y are ignored, as in Gazebo's
 * physics. A visual (Gazebo's renderer): at pos in the world frame, `pose` ignored. Each ignored
 * non-zero value is described in `notes` (for the load's warnings).
 * @throws HeightmapError as loadHeightmapGrid().
 */
TriangleMesh placedHeightmap(const HeightmapParams& params, const Eigen::Affine3d& pose, bool collision,
                             std::vector<std::string>& notes);

// The readers behind loadHeightmapGrid(), one per file kind.

/// A square raster, row 0 first (the image's top row), with what Gazebo derives from it.
struct HeightmapRaster
{
  int side = 0;                ///< width = height, in pixels
  std::vector<double> values;  ///< values[row * side + col]: pixel / 255 or / 65535, or elevation [m]
  double max_elevation = 0.0;  ///< Gazebo's HeightmapData::GetMaxElevation()
  double min_elevation = 0.0;  ///< DEMs: Dem::GetMinElevation(); 0 for images
  bool is_dem = false;
  Eigen::Vector2d extent{ 0.0, 0.0 };  ///< DEMs: width and height on the WGS84 sphere [m]
  std::string source;
};

/// What GDAL says of a heightmap file when it opens it (from the header: no pixel is read).
struct HeightmapProbe
{
  bool image = false;  ///< GDAL's PNG or JPEG driver reads it (Gazebo then loads it as an image)
  unsigned int width = 0, height = 0;
};

/// GDAL's look at `file`. @throws HeightmapError when GDAL cannot open it at all.
HeightmapProbe probeHeightmap(const std::string& file);

/// True when GDAL reads `file` with its PNG or JPEG driver (Gazebo then loads it as an image).
/// @throws HeightmapError when GDAL cannot open it at all.
bool isHeightmapImage(const std::string& file);

/**
 * Refuses an image whose header declares more than MAX_HEIGHTMAP_SAMPLES pixels per side, before
 * its pixels are decoded: at sampling 1 (the least) such an image gives more vertices per side than
 * map_builder builds anyway, and decoding it first would cost width * height * (1 to 8) bytes for
 * FreeImage and 8 bytes per pixel for the raster (a 1 MB PNG of 32769 x 32769 pixels: 9 GB).
 * @throws HeightmapError naming the file and the declared size.
 */
void checkHeightmapImageSize(const std::string& file, unsigned long width, unsigned long height);

/// An 8/16-bit image through FreeImage, as common::Image and ImageHeightmap see it.
HeightmapRaster readHeightmapImage(const std::string& file);

/// A one-band DEM through GDAL, as common::Dem reads it.
HeightmapRaster readHeightmapDem(const std::string& file);

}  // namespace detail
}  // namespace map_builder::core
