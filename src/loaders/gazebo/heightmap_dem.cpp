// Heightmap files through GDAL: which reader Gazebo 11 uses for a file
// (common/HeightmapDataLoader.cc) and DEMs as its common::Dem reads them (common/Dem.cc).

#include <cpl_error.h>
#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <mutex>

#include "loaders/gazebo/internal/heightmap.h"
#include "loaders/internal/load_inputs.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
/// Radius of the sphere common::SphericalCoordinates::Distance measures on [m].
constexpr double EARTH_RADIUS = 6371000.0;

void registerGdalDrivers()
{
  static std::once_flag once;
  std::call_once(once, [] { GDALAllRegister(); });
}

/// For its lifetime, GDAL's messages on this thread are kept instead of printed (the core prints nothing).
class QuietGdal
{
public:
  QuietGdal()
  {
    CPLPushErrorHandler(CPLQuietErrorHandler);
    CPLErrorReset();
  }
  ~QuietGdal() { CPLPopErrorHandler(); }
  QuietGdal(const QuietGdal&) = delete;
  QuietGdal& operator=(const QuietGdal&) = delete;

  /// ": <GDAL's last message>", or "" when it gave none.
  static std::string reason()
  {
    const char* message = CPLGetLastErrorMsg();
    return message != nullptr && message[0] != '\0' ? std::string(": ") + message : std::string();
  }
};

struct DatasetCloser
{
  void operator()(GDALDataset* dataset) const { GDALClose(dataset); }
};
using Dataset = std::unique_ptr<GDALDataset, DatasetCloser>;

Dataset openDataset(const std::string& file)
{
  registerGdalDrivers();
  recordFileRead(file);
  Dataset dataset(static_cast<GDALDataset*>(GDALOpen(file.c_str(), GA_ReadOnly)));
  if (!dataset)
    throw HeightmapError("GDAL cannot read '" + file + "'" + QuietGdal::reason() +
                         " (Gazebo 11 opens heightmaps with GDAL: PNG or JPEG images, or a DEM in any raster format "
                         "GDAL reads, such as GeoTIFF)");
  // A DEM may come with files beside it (world file, .prj, .aux.xml) that place or scale it.
  char** files = dataset->GetFileList();
  for (char** name = files; name != nullptr && *name != nullptr; ++name)
    recordFileRead(*name);
  CSLDestroy(files);
  return dataset;
}

bool isPowerOfTwo(unsigned int x)
{
  return x != 0 && (x & (x - 1)) == 0;
}

/// ignition::math::roundUpPowerOfTwo: the smallest power of two >= x (1 for x = 0).
unsigned int roundUpPowerOfTwo(unsigned int x)
{
  unsigned int power = 1;
  while (power < x)
    power <<= 1;
  return power;
}

/// Dem::Load: a side of 2^n + 1 stays, any other is padded up to the next 2^n + 1.
unsigned int paddedSide(unsigned int pixels)
{
  return isPowerOfTwo(pixels - 1) ? pixels : roundUpPowerOfTwo(pixels) + 1;
}

/// common::SphericalCoordinates::Distance: haversine on a sphere of EARTH_RADIUS, angles in degrees.
double sphereDistance(double lat_a, double lon_a, double lat_b, double lon_b)
{
  const double to_rad = M_PI / 180.0;
  const double d_lat = (lat_b - lat_a) * to_rad, d_lon = (lon_b - lon_a) * to_rad;
  const double a = std::sin(d_lat / 2) * std::sin(d_lat / 2) +
                   std::sin(d_lon / 2) * std::sin(d_lon / 2) * std::cos(lat_a * to_rad) * std::cos(lat_b * to_rad);
  return EARTH_RADIUS * 2.0 * std::atan2(std::sqrt(a), std::sqrt(1.0 - a));
}

struct TransformDeleter
{
  void operator()(OGRCoordinateTransformation* transform) const { OCTDestroyCoordinateTransformation(transform); }
};
}  // namespace

HeightmapProbe probeHeightmap(const std::string& file)
{
  QuietGdal quiet;
  const Dataset dataset = openDataset(file);
  const std::string driver = dataset->GetDriver() != nullptr ? dataset->GetDriver()->GetDescription() : "";
  HeightmapProbe probe;
  probe.image = driver == "PNG" || driver == "JPEG";
  probe.width = unsigned(std::max(0, dataset->GetRasterXSize()));
  probe.height = unsigned(std::max(0, dataset->GetRasterYSize()));
  return probe;
}

bool isHeightmapImage(const std::string& file)
{
  return probeHeightmap(file).image;
}

HeightmapRaster readHeightmapDem(const std::string& file)
{
  QuietGdal quiet;
  const Dataset dataset = openDataset(file);
  const std::string driver = dataset->GetDriver() != nullptr ? dataset->GetDriver()->GetDescription() : "?";
  const int bands = dataset->GetRasterCount();
  if (bands != 1)
    throw HeightmapError("the DEM '" + file + "' (GDAL driver " + driver + ") has " + std::to_string(bands) +
                         " bands; Gazebo 11 reads DEMs of exactly one band");
  GDALRasterBand* band = dataset->GetRasterBand(1);
  const int x_size = dataset->GetRasterXSize(), y_size = dataset->GetRasterYSize();
  if (x_size <= 0 || y_size <= 0)
    throw HeightmapError("the DEM '" + file + "' has no pixels");

  // Dem::GetGeoReference: the corners (0, 0), (xSize, 0), (0, ySize) in WGS84; Gazebo 11 stops
  // on a DEM it cannot georeference.
  double geo[6];
  const char* wkt = dataset->GetProjectionRef();
  if (dataset->GetGeoTransform(geo) != CE_None || wkt == nullptr || wkt[0] == '\0')
    throw HeightmapError("the DEM '" + file +
                         "' has no georeference (geotransform and coordinate system); Gazebo 11 needs one to load "
                         "a DEM");
  OGRSpatialReference source, target;
  if (source.importFromWkt(wkt) != OGRERR_NONE)
    throw HeightmapError("the DEM '" + file + "' has a coordinate system GDAL cannot read" + QuietGdal::reason());
  target.SetWellKnownGeogCS("WGS84");
  // Longitude first, latitude second on both sides, whatever the authority's axis order.
  source.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  target.SetAxisMappingStrategy(OAMS_TRADITIONAL_GIS_ORDER);
  const std::unique_ptr<OGRCoordinateTransformation, TransformDeleter> to_wgs84(
      OGRCreateCoordinateTransformation(&source, &target));
  if (!to_wgs84)
    throw HeightmapError("the DEM '" + file + "' cannot be transformed to WGS84" + QuietGdal::reason());
  auto corner = [&](double px, double py, double& lat, double& lon)
  {
    double x = geo[0] + px * geo[1] + py * geo[2];
    double y = geo[3] + px * geo[4] + py * geo[5];
    if (!to_wgs84->Transform(1, &x, &y))
      throw HeightmapError("the DEM '" + file + "' corner (" + std::to_string(px) + ", " + std::to_string(py) +
                           ") cannot be transformed to WGS84" + QuietGdal::reason());
    lon = x;
    lat = y;
  };
  double ul_lat, ul_lon, ur_lat, ur_lon, ll_lat, ll_lon;
  corner(0.0, 0.0, ul_lat, ul_lon);
  corner(x_size, 0.0, ur_lat, ur_lon);
  corner(0.0, y_size, ll_lat, ll_lon);

  HeightmapRaster raster;
  raster.is_dem = true;
  raster.extent =
      Eigen::Vector2d(sphereDistance(ul_lat, ul_lon, ur_lat, ur_lon), sphereDistance(ul_lat, ul_lon, ll_lat, ll_lon));
  const unsigned int side = std::max(paddedSide(unsigned(x_size)), paddedSide(unsigned(y_size)));
  if (side > unsigned(MAX_HEIGHTMAP_SAMPLES))
    throw HeightmapError("the DEM '" + file + "' is " + std::to_string(x_size) + " x " + std::to_string(y_size) +
                         " pixels (padded to " + std::to_string(side) + " per side), more than the " +
                         std::to_string(MAX_HEIGHTMAP_SAMPLES) + " per side map_builder builds");
  raster.side = int(side);

  // Dem::LoadData: resample (GDAL's nearest neighbour) to the padded side along the longer axis,
  // keeping the aspect ratio with the fraction cut off, then pad the rest with zeros.
  unsigned int dest_width, dest_height;
  if (x_size > y_size)
  {
    const float ratio = float(x_size) / float(y_size);
    dest_width = side;
    dest_height = unsigned(float(dest_width) / ratio);
  }
  else
  {
    const float ratio = float(y_size) / float(x_size);
    dest_height = side;
    dest_width = unsigned(float(dest_height) / ratio);
  }
  std::vector<float> buffer(std::size_t(dest_width) * dest_height);
  if (band->RasterIO(GF_Read, 0, 0, x_size, y_size, buffer.data(), int(dest_width), int(dest_height), GDT_Float32, 0,
                     0) != CE_None)
    throw HeightmapError("GDAL cannot read the elevations of '" + file + "'" + QuietGdal::reason());
  std::vector<float> elevations(std::size_t(side) * side, 0.0f);
  for (unsigned int y = 0; y < dest_height; ++y)
    std::copy(buffer.begin() + std::ptrdiff_t(y) * dest_width, buffer.begin() + std::ptrdiff_t(y + 1) * dest_width,
              elevations.begin() + std::ptrdiff_t(y) * side);

  // Dem::Load: min and max over the padded data, NODATA values left out.
  int has_no_data = 0;
  const double no_data = band->GetNoDataValue(&has_no_data);
  float min = std::numeric_limits<float>::max(), max = -std::numeric_limits<float>::max();
  for (const float e : elevations)
  {
    if (!std::isfinite(e) || (has_no_data && e == float(no_data)))
      continue;
    min = std::min(min, e);
    max = std::max(max, e);
  }
  if (min > max)
    throw HeightmapError("the DEM '" + file + "' holds only NODATA values");
  raster.min_elevation = min;
  raster.max_elevation = max;
  raster.values.assign(elevations.begin(), elevations.end());
  raster.source =
      driver + " DEM, " + std::to_string(x_size) + " x " + std::to_string(y_size) + " pixels" +
      (dest_width != unsigned(x_size) || dest_height != unsigned(y_size) || side != dest_width || side != dest_height
           ? " (resampled to " + std::to_string(dest_width) + " x " + std::to_string(dest_height) + ", padded to " +
                 std::to_string(side) + " x " + std::to_string(side) + ")"
           : "") +
      ", elevations " + std::to_string(min) + " to " + std::to_string(max) + " m";
  return raster;
}

}  // namespace detail
}  // namespace map_builder::core
