// <heightmap> tests. The images are written here byte by byte (a small PNG encoder over zlib,
// independent of the FreeImage reader under test; JPEG through FreeImage's writer) and the DEMs
// with GDAL; every expected height, triangle and cell is worked out by hand from the Gazebo 11
// rules listed in src/loaders/gazebo/internal/heightmap.h, in the comments next to it.

#include <FreeImage.h>
#include <gdal_priv.h>
#include <gtest/gtest.h>
#include <ogr_spatialref.h>
#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>
#include <vector>

#include "loaders/gazebo/internal/heightmap.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/util/errors.h"
#include "map_builder/voxel/voxelizer.h"
#include "png_test_image.h"
#include "test_helpers.h"

namespace map_builder::core
{
namespace
{
namespace fs = std::filesystem;
using detail::HeightmapGrid;
using detail::HeightmapParams;
using test::writeGrey8;
using test::writePng;
const double PI = 3.14159265358979323846;

// ------------------------------------------------------------------------- fixture writers

/// A grey JPEG of one value written by FreeImage at its best quality.
void writeUniformJpeg(const std::string& path, int side, int value)
{
  FIBITMAP* bitmap = FreeImage_Allocate(side, side, 8);
  ASSERT_NE(bitmap, nullptr);
  for (int y = 0; y < side; ++y)
    for (int x = 0; x < side; ++x)
      FreeImage_GetScanLine(bitmap, y)[x] = BYTE(value);
  ASSERT_TRUE(FreeImage_Save(FIF_JPEG, bitmap, path.c_str(), JPEG_QUALITYSUPERB));
  FreeImage_Unload(bitmap);
}

/// Degrees of longitude (along the equator) or latitude that span `metres` on Gazebo's 6371 km sphere.
double degreesFor(double metres)
{
  return metres / 6371000.0 * 180.0 / PI;
}

/**
 * A one-band Float32 GeoTIFF in WGS84 whose top-left corner is at (0 deg, 0 deg), pixels of
 * `pixel_m` metres east and south; `elevations` rows top first. `bands` > 1 repeats the band.
 */
void writeDem(const std::string& path, int width, int height, double pixel_m, const std::vector<float>& elevations,
              bool georeferenced = true, int bands = 1, const double* no_data = nullptr)
{
  GDALAllRegister();
  GDALDriver* driver = GetGDALDriverManager()->GetDriverByName("GTiff");
  ASSERT_NE(driver, nullptr);
  GDALDataset* dataset = driver->Create(path.c_str(), width, height, bands, GDT_Float32, nullptr);
  ASSERT_NE(dataset, nullptr);
  if (georeferenced)
  {
    double transform[6] = { 0.0, degreesFor(pixel_m), 0.0, 0.0, 0.0, -degreesFor(pixel_m) };
    dataset->SetGeoTransform(transform);
    OGRSpatialReference wgs84;
    wgs84.SetWellKnownGeogCS("WGS84");
    char* wkt = nullptr;
    wgs84.exportToWkt(&wkt);
    dataset->SetProjection(wkt);
    CPLFree(wkt);
  }
  for (int b = 1; b <= bands; ++b)
  {
    std::vector<float> copy = elevations;
    EXPECT_EQ(dataset->GetRasterBand(b)->RasterIO(GF_Write, 0, 0, width, height, copy.data(), width, height,
                                                  GDT_Float32, 0, 0),
              CE_None);
    if (no_data != nullptr)
      dataset->GetRasterBand(b)->SetNoDataValue(*no_data);
  }
  GDALClose(dataset);
}

// ------------------------------------------------------------------------- worlds and grids

class Heightmaps : public ::testing::Test
{
protected:
  std::string file(const std::string& name) const
  {
    fs::create_directories(fs::path(temp_.file(name)).parent_path());
    return temp_.file(name);
  }
  /// A world with one static model `name` whose collision (or visual) is `heightmap` (the inside of <heightmap>).
  std::string world(const std::string& heightmap, const std::string& model_pose = "0 0 0 0 0 0",
                    const std::string& name = "terrain", bool visual = false)
  {
    const std::string geometry = "<geometry><heightmap>" + heightmap + "</heightmap></geometry>";
    const std::string path = file("terrain.world");
    std::ofstream(path) << "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\"><world name=\"w\"><model name=\"" << name
                        << "\"><static>true</static><pose>" << model_pose << "</pose><link name=\"link\">"
                        << (visual ? "<visual name=\"v\">" : "<collision name=\"c\">") << geometry
                        << (visual ? "</visual>" : "</collision>") << "</link></model></world></sdf>\n";
    return path;
  }
  void expectError(const std::string& path, std::initializer_list<std::string> fragments)
  {
    try
    {
      loadModel(path);
      ADD_FAILURE() << "no ModelLoadError for " << path;
    }
    catch (const ModelLoadError& e)
    {
      const std::string message = e.what();
      for (const std::string& fragment : fragments)
        EXPECT_NE(message.find(fragment), std::string::npos) << "'" << fragment << "' not in: " << message;
      EXPECT_EQ(message.find('\n'), std::string::npos) << "multi-line message: " << message;
    }
  }
  HeightmapGrid grid(const std::string& image, const Eigen::Vector3d& size, unsigned int sampling = 2,
                     bool size_given = true)
  {
    HeightmapParams params;
    params.file = image;
    params.size = size;
    params.size_given = size_given;
    params.sampling = sampling;
    return detail::loadHeightmapGrid(params);
  }

  const test::TempDir temp_{ "map_builder_heightmap_test" };
};

/// The highest occupied layer of column (i, j), or -1.
int topLayer(const DenseGrid& grid, int i, int j)
{
  for (int k = grid.spec().nz() - 1; k >= 0; --k)
    if (grid.occupied(i, j, k))
      return k;
  return -1;
}

DenseGrid voxelize(const LoadedModel& model, const GridSpec& spec, bool fill = false)
{
  VoxelizeOptions options;
  options.fill_interior = fill;
  return FastVoxelizer().voxelize(model.mesh, spec, options);
}

// The 3 x 3 test image: one white pixel in the top-right corner, the rest black.
const std::vector<std::uint32_t> CORNER_PEAK = { 0, 0, 255, 0, 0, 0, 0, 0, 0 };

// ------------------------------------------------------------------------- cells by hand

// 3 x 3 pixels, <size>4 4 2</size>, <pos>0 0 0.25</pos>, sampling 2: N = (3 - 1) * 2 + 1 = 5
// vertices per side, 1 m apart, vertex (col, row) at x = -2 + col, y = 2 - row. Max colour 255
// (clamped to 1.0), so height = pixel / 255 * 2. The white pixel (row 0, col 2) is vertex (4, 0) at
// (2, 2): height 2. Bilinear midpoints: (3, 0) and (4, 1) are 1.0, (3, 1) the mean of four pixels 0.5.
// Cell (col 3, row 0), x in [1, 2], y in [1, 2], with u = x - 1, v = 2 - y: ODE's triangles are
// ABC = A(1, 2) 1.0, B(2, 2) 2.0, C(1, 1) 0.5 where u + v <= 1: h = 1 + u - 0.5 v, and
// DBC, D(2, 1) 1.0, where u + v >= 1: h = 1.5 + 0.5 u - v. The other diagonal (A-D) would give
// h = 1 + u - v (v <= u) and 1 + 0.5 u - 0.5 v (v >= u). z = h + 0.25; the bottom at 0.25 - 1 = -0.75.
// Grid: g 0.1, origin (-2.05, -2.05, -1.0037), layer k spans [-1.0037 + 0.1 k, -0.9037 + 0.1 k].
class HandWorkedTerrain : public Heightmaps
{
protected:
  void SetUp() override
  {
    writeGrey8(file("peak.png"), 3, CORNER_PEAK);
    path_ = world("<uri>peak.png</uri><size>4 4 2</size><pos>0 0 0.25</pos>");
    model_ = loadModel(path_);
  }
  GridSpec spec() const { return test::makeSpec(-2.05, -2.05, -1.0037, 0.1, 42, 42, 36, 0); }

  std::string path_;
  LoadedModel model_;
};

TEST_F(HandWorkedTerrain, TrianglesAreTheSurfaceWallsAndBottom)
{
  // 2 (N - 1)^2 = 32 surface, 4 walls of 2 (N - 1) = 8, bottom 2.
  EXPECT_EQ(model_.mesh.size(), 32u + 32u + 2u);
  EXPECT_TRUE(model_.warnings.empty());
  const Eigen::AlignedBox3d bounds = model_.mesh.bounds();
  EXPECT_NEAR(bounds.min().x(), -2.0, 1e-12);
  EXPECT_NEAR(bounds.max().y(), 2.0, 1e-12);
  EXPECT_NEAR(bounds.min().z(), -0.75, 1e-12);
  EXPECT_NEAR(bounds.max().z(), 2.25, 1e-6);
}

TEST_F(HandWorkedTerrain, ColumnInsideTriangleAbc)
{
  // Column i 32, j 37: x [1.15, 1.25], y [1.65, 1.75], so u [0.15, 0.25], v [0.25, 0.35], all in ABC.
  // h from 1 + 0.15 - 0.175 = 0.975 to 1 + 0.25 - 0.125 = 1.125; z from 1.225 (layer 22.29) to 1.375 (23.79).
  const DenseGrid cells = voxelize(model_, spec());
  EXPECT_EQ(topLayer(cells, 32, 37), 23);
  EXPECT_TRUE(cells.occupied(32, 37, 22));
  EXPECT_FALSE(cells.occupied(32, 37, 21));
  // The bottom at -0.75 lies in layer 2.537.
  EXPECT_TRUE(cells.occupied(32, 37, 2));
  EXPECT_FALSE(cells.occupied(32, 37, 3));
  EXPECT_FALSE(cells.occupied(32, 37, 1));
}

TEST_F(HandWorkedTerrain, ColumnAcrossTheDiagonalShowsOdesSplit)
{
  // Column i 35, j 35: x, y [1.45, 1.55]: u [0.45, 0.55], v [0.45, 0.55]. ODE's split: the highest point
  // is (u 0.55, v 0.45) on the diagonal, 0.5 + 1.5 * 0.55 = 1.325, z 1.575 (layer 25.79); the lowest
  // (0.45, 0.55), 1.175, z 1.425 (24.29). Split along A-D instead, the top would be 1 + 0.1 = 1.1, z 1.35
  // (layer 23.54), leaving layers 24 and 25 free.
  const DenseGrid cells = voxelize(model_, spec());
  EXPECT_EQ(topLayer(cells, 35, 35), 25);
  EXPECT_TRUE(cells.occupied(35, 35, 24));
  EXPECT_FALSE(cells.occupied(35, 35, 23));
}

TEST_F(HandWorkedTerrain, TheImagesTopRightPixelLandsAtPlusXPlusY)
{
  const DenseGrid cells = voxelize(model_, spec());
  // Column i 39, j 39: x, y [1.85, 1.95]: u [0.85, 0.95], v [0.05, 0.15]; the top is in DBC at
  // (0.95, 0.05): 1.5 + 0.475 - 0.05 = 1.925, z 2.175 (layer 31.79).
  EXPECT_EQ(topLayer(cells, 39, 39), 31);
  // The other three corners (image top-left, bottom-left, bottom-right) are black: flat at z 0.25 (layer 12.54).
  EXPECT_EQ(topLayer(cells, 1, 40), 12);  // x [-1.95, -1.85], y [1.95, 2.05] holds the north wall: still 12
  EXPECT_EQ(topLayer(cells, 1, 1), 12);
  EXPECT_EQ(topLayer(cells, 39, 1), 12);
}

TEST_F(HandWorkedTerrain, FillInteriorFillsTheGroundDownToTheBottom)
{
  const DenseGrid surface = voxelize(model_, spec());
  const DenseGrid filled = voxelize(model_, spec(), true);
  // Column i 10, j 10 (x, y [-1.05, -0.95]) is flat: surface in layer 12, bottom in layer 2.
  for (int k = 3; k <= 11; ++k)
  {
    EXPECT_FALSE(surface.occupied(10, 10, k)) << k;
    EXPECT_TRUE(filled.occupied(10, 10, k)) << k;
  }
  EXPECT_FALSE(filled.occupied(10, 10, 1));
  EXPECT_FALSE(filled.occupied(10, 10, 13));
  // Outside the terrain (x [2.05, 2.15]) nothing is filled.
  EXPECT_EQ(topLayer(filled, 41, 20), -1);
}

TEST(HeightmapSolid, OneCellIsSplitFromItsPlusXPlusYCornerToItsMinusXMinusYCorner)
{
  // Two samples per side over 2 x 2 m: A (col 0, row 0) at (-1, 1), B (1, 1), C (-1, -1), D (1, -1).
  HeightmapGrid grid;
  grid.samples = 2;
  grid.size = Eigen::Vector3d(2, 2, 1);
  grid.heights = { 0.5f, 1.0f, 2.0f, 4.0f };  // A B (row 0), C D (row 1)
  const TriangleMesh solid = detail::heightmapSolid(grid, 10.0);
  ASSERT_EQ(solid.size(), 2u + 4u * 2u + 2u);
  const Eigen::Vector3d a(-1, 1, 10.5), b(1, 1, 11), c(-1, -1, 12), d(1, -1, 14);
  EXPECT_EQ(solid.triangles[0], (Triangle{ a, c, b }));
  EXPECT_EQ(solid.triangles[1], (Triangle{ d, b, c }));
  // Walls and bottom reach z = 10 - 1 = 9 and nothing lies lower.
  EXPECT_EQ(solid.bounds().min(), Eigen::Vector3d(-1, -1, 9));
  EXPECT_EQ(solid.bounds().max(), Eigen::Vector3d(1, 1, 14));
}

TEST_F(Heightmaps, FlatTerrainFilledIsExactlyItsBox)
{
  // Every pixel 100: max colour 100 / 255, so every height is 100/255 * 0.5 / (100/255) = 0.5.
  // The solid is the box x [-1, 1], y [-0.8, 0.8], z [0.3 - 1, 0.3 + 0.5] = [-0.7, 0.8].
  writeGrey8(file("flat.png"), 3, std::vector<std::uint32_t>(9, 100));
  const LoadedModel model = loadModel(world("<uri>flat.png</uri><size>2 1.6 0.5</size><pos>0 0 0.3</pos>"));
  const GridSpec spec = test::makeSpec(-1.23, -1.07, -0.93, 0.1, 25, 22, 20, 0);
  // Cells touching the box: i 2..22 (21: [-1.03, -0.93] to [0.97, 1.07]), j 2..18 (17), k 2..17 (16).
  EXPECT_EQ(voxelize(model, spec, true).occupiedCount(), 21u * 17u * 16u);
  // In surface mode the 19 x 15 x 14 cells strictly inside stay free.
  EXPECT_EQ(voxelize(model, spec).occupiedCount(), 21u * 17u * 16u - 19u * 15u * 14u);
}

// ------------------------------------------------------------------------- pixels to heights

TEST_F(Heightmaps, EightBitHeightsAreNormalisedByTheBrightestPixel)
{
  // Max 200 (clamped to 200/255): height = pixel / 200 * 4. Vertex (2 col, 2 row) is pixel (1, 1).
  writeGrey8(file("grey.png"), 3, { 0, 50, 100, 150, 200, 100, 0, 0, 0 });
  const HeightmapGrid g = grid(file("grey.png"), Eigen::Vector3d(8, 8, 4));
  ASSERT_EQ(g.samples, 5);
  EXPECT_NEAR(g.height(0, 0), 0.0, 1e-6);
  EXPECT_NEAR(g.height(2, 0), 1.0, 1e-6);  // 50
  EXPECT_NEAR(g.height(4, 0), 2.0, 1e-6);  // 100
  EXPECT_NEAR(g.height(1, 0), 0.5, 1e-6);  // (0 + 50) / 2
  EXPECT_NEAR(g.height(0, 2), 3.0, 1e-6);  // 150
  EXPECT_NEAR(g.height(2, 2), 4.0, 1e-6);  // 200
  EXPECT_NEAR(g.height(3, 3), 1.5, 1e-6);  // (200 + 100 + 0 + 0) / 4 = 75
  EXPECT_NEAR(g.height(4, 4), 0.0, 1e-6);
}

TEST_F(Heightmaps, AnEightBitPixelOfOneMakesGazeboScaleBy255)
{
  // Image::GetMaxColor compares clamped colours: a pixel of 1 stays 1.0 (3.0 summed) and beats 200
  // (200/255 each), so the max is 1.0 and height = pixel / 255 * 4: 200 gives 3.1372549.
  writeGrey8(file("one.png"), 3, { 0, 50, 100, 150, 200, 100, 1, 0, 0 });
  const HeightmapGrid g = grid(file("one.png"), Eigen::Vector3d(8, 8, 4));
  EXPECT_NEAR(g.height(2, 2), 200.0 / 255.0 * 4.0, 1e-6);
  EXPECT_NEAR(g.height(4, 0), 100.0 / 255.0 * 4.0, 1e-6);
  EXPECT_NEAR(g.height(0, 4), 1.0 / 255.0 * 4.0, 1e-6);
}

TEST_F(Heightmaps, SixteenBitHeightsUseTheWholeValue)
{
  // 16-bit grey: value / 65535, normalised by the max 40000: height = value / 40000 * 8.
  writePng(file("deep.png"), 3, 3, 16, 0, { 0, 10000, 40000, 20000, 300, 65535 / 5, 0, 0, 0 });
  const HeightmapGrid g = grid(file("deep.png"), Eigen::Vector3d(8, 8, 8));
  EXPECT_NEAR(g.height(2, 0), 2.0, 1e-5);
  EXPECT_NEAR(g.height(4, 0), 8.0, 1e-5);
  EXPECT_NEAR(g.height(3, 0), 5.0, 1e-5);  // (10000 + 40000) / 2
  EXPECT_NEAR(g.height(2, 2), 300.0 / 40000.0 * 8, 1e-6);
  EXPECT_NE(g.source.find("16-bit"), std::string::npos) << g.source;
}

TEST_F(Heightmaps, RgbHeightsComeFromTheFirstChannelInFreeImagesOrder)
{
  // FreeImage keeps 24-bit pixels as B G R on little-endian machines and Gazebo reads channel 0:
  // blue. The brightest pixel (200, 200, 200) sets the max to 200/255.
  writePng(file("rgb.png"), 3, 3, 8, 2, { 200, 200, 200, 0,  0,  100, 100, 0, 0,  //
                                          0,   0,   0,   50, 50, 50,  0,   0, 0,  //
                                          0,   0,   0,   0,  0,  0,   0,   0, 0 });
  const HeightmapGrid g = grid(file("rgb.png"), Eigen::Vector3d(8, 8, 4));
  EXPECT_NEAR(g.height(0, 0), 4.0, 1e-6);  // grey 200
  EXPECT_NEAR(g.height(2, 0), 2.0, 1e-6);  // blue 100
  EXPECT_NEAR(g.height(4, 0), 0.0, 1e-6);  // red 100 only
  EXPECT_NEAR(g.height(2, 2), 1.0, 1e-6);  // grey 50
}

TEST_F(Heightmaps, SamplingSetsTheVertexCount)
{
  writeGrey8(file("grey.png"), 3, { 0, 50, 100, 150, 200, 100, 0, 0, 0 });
  EXPECT_EQ(grid(file("grey.png"), Eigen::Vector3d(8, 8, 4), 1).samples, 3);
  const HeightmapGrid four = grid(file("grey.png"), Eigen::Vector3d(8, 8, 4), 4);
  ASSERT_EQ(four.samples, 9);
  // Vertex (1, 0) is a quarter of the way from pixel 0 to 50: 12.5 / 200 * 4 = 0.25.
  EXPECT_NEAR(four.height(1, 0), 0.25, 1e-6);
  EXPECT_NEAR(four.height(4, 4), 4.0, 1e-6);

  // In SDF, a sampling that is no power of 2 falls back to 2 with a warning, as Gazebo does.
  const LoadedModel model = loadModel(world("<uri>grey.png</uri><size>8 8 4</size><sampling>3</sampling>"));
  EXPECT_EQ(model.mesh.size(), 2u * 4 * 4 + 4u * 2 * 4 + 2);
  ASSERT_EQ(model.warnings.size(), 1u);
  EXPECT_NE(model.warnings[0].find("sampling 3 is not a power of 2"), std::string::npos) << model.warnings[0];
  EXPECT_EQ(loadModel(world("<uri>grey.png</uri><size>8 8 4</size><sampling>1</sampling>")).mesh.size(),
            2u * 2 * 2 + 4u * 2 * 2 + 2);
}

TEST_F(Heightmaps, GreyJpegIsRead)
{
  // One grey value everywhere: whatever the decoder gives back is also the max, so every height is size.z.
  writeUniformJpeg(file("flat.jpg"), 5, 180);
  const HeightmapGrid g = grid(file("flat.jpg"), Eigen::Vector3d(4, 4, 3));
  ASSERT_EQ(g.samples, 9);
  for (float h : g.heights)
    EXPECT_NEAR(h, 3.0, 1e-5);
  EXPECT_NE(g.source.find("JPEG"), std::string::npos) << g.source;
}

// ------------------------------------------------------------------------- DEMs

TEST_F(Heightmaps, DemTakesItsExtentAndElevationsWithoutSize)
{
  // 5 x 5 pixels of 20 m at the equator: 100 m by 100 m on Gazebo's sphere. Elevations 10 + 10 col + row
  // (10 to 54): no <size>, so size.z = 54 - 10 and the z scale 44 / 44 = 1: heights are the elevations.
  std::vector<float> e;
  for (int row = 0; row < 5; ++row)
    for (int col = 0; col < 5; ++col)
      e.push_back(float(10 + 10 * col + row));
  writeDem(file("dem.tif"), 5, 5, 20.0, e);
  const HeightmapGrid g = grid(file("dem.tif"), Eigen::Vector3d(1, 1, 1), 2, false);
  ASSERT_EQ(g.samples, 9);
  EXPECT_NEAR(g.size.x(), 100.0, 1e-6);
  EXPECT_NEAR(g.size.y(), 100.0, 1e-6);
  EXPECT_NEAR(g.size.z(), 44.0, 1e-6);
  EXPECT_NEAR(g.height(0, 0), 10.0, 1e-5);
  EXPECT_NEAR(g.height(8, 0), 50.0, 1e-5);
  EXPECT_NEAR(g.height(8, 8), 54.0, 1e-5);
  EXPECT_NEAR(g.height(1, 1), (10 + 20 + 11 + 21) / 4.0, 1e-5);
  EXPECT_NE(g.source.find("GTiff DEM"), std::string::npos) << g.source;

  // With <size> 50 50 22 the scale is 22 / 44 = 0.5.
  const HeightmapGrid sized = grid(file("dem.tif"), Eigen::Vector3d(50, 50, 22), 2, true);
  EXPECT_NEAR(sized.size.x(), 50.0, 1e-12);
  EXPECT_NEAR(sized.height(8, 8), 27.0, 1e-5);

  // Through SDF: the top of the terrain is 54 + pos.z, its bottom pos.z - 1.
  const LoadedModel model = loadModel(world("<uri>dem.tif</uri><pos>0 0 -40</pos>"));
  EXPECT_NEAR(model.mesh.bounds().max().z(), 14.0, 1e-5);
  EXPECT_NEAR(model.mesh.bounds().min().z(), -41.0, 1e-9);
  EXPECT_NEAR(model.mesh.bounds().max().x(), 50.0, 1e-6);
}

TEST_F(Heightmaps, DemIsPaddedToASquareOfTwoToTheNPlusOne)
{
  // 5 x 3 pixels: side max(5, 2^2 + 1) = 5; the longer side keeps 5, the other 5 / (5/3) = 3 rows, and
  // rows 3 and 4 are zero padding. The extent is measured over the 3 real rows (60 m) but the
  // terrain stretches 5 rows over it, as in Gazebo. Min elevation 0 (the padding), max 34.
  std::vector<float> e;
  for (int row = 0; row < 3; ++row)
    for (int col = 0; col < 5; ++col)
      e.push_back(float(20 + 3 * col + row));
  writeDem(file("strip.tif"), 5, 3, 20.0, e);
  const HeightmapGrid g = grid(file("strip.tif"), Eigen::Vector3d(1, 1, 1), 2, false);
  ASSERT_EQ(g.samples, 9);
  EXPECT_NEAR(g.size.y(), 60.0, 1e-6);
  EXPECT_NEAR(g.size.z(), 34.0, 1e-6);
  EXPECT_NEAR(g.height(8, 4), 34.0, 1e-5);  // pixel (row 2, col 4)
  EXPECT_NEAR(g.height(8, 5), 17.0, 1e-5);  // half way to the padding
  for (int col = 0; col < 9; ++col)
    EXPECT_EQ(g.height(col, 8), 0.0f) << col;
}

TEST_F(Heightmaps, DemNoDataIsLeftOutOfTheRangeAndFlattenedToZero)
{
  std::vector<float> e(25, 100.0f);
  e[12] = -9999.0f;  // the centre pixel
  e[0] = 150.0f;
  const double no_data = -9999.0;
  writeDem(file("holes.tif"), 5, 5, 20.0, e, true, 1, &no_data);
  const HeightmapGrid g = grid(file("holes.tif"), Eigen::Vector3d(1, 1, 1), 2, false);
  EXPECT_NEAR(g.size.z(), 50.0, 1e-6);  // 150 - 100
  EXPECT_NEAR(g.height(0, 0), 150.0, 1e-4);
  EXPECT_EQ(g.height(4, 4), 0.0f);
}

// ------------------------------------------------------------------------- placement

TEST_F(Heightmaps, CollisionPoseTranslationIsIgnoredAndItsRotationKept)
{
  // Yaw 90 deg turns the peak from (2, 2) to (-2, 2); the translation 10 0 5 is ignored (warned).
  writeGrey8(file("peak.png"), 3, CORNER_PEAK);
  const LoadedModel model =
      loadModel(world("<uri>peak.png</uri><size>4 4 2</size><pos>0 0 0.25</pos>", "10 0 5 0 0 1.5707963267948966"));
  Eigen::Vector3d top(0, 0, -1e9);
  for (const Triangle& t : model.mesh.triangles)
    for (const Eigen::Vector3d& v : t)
      if (v.z() > top.z())
        top = v;
  EXPECT_NEAR(top.x(), -2.0, 1e-9);
  EXPECT_NEAR(top.y(), 2.0, 1e-9);
  EXPECT_NEAR(top.z(), 2.25, 1e-6);
  ASSERT_EQ(model.warnings.size(), 1u);
  EXPECT_NE(model.warnings[0].find("model 'terrain'"), std::string::npos) << model.warnings[0];
  EXPECT_NE(model.warnings[0].find("translation (10, 0, 5) of its pose is ignored"), std::string::npos)
      << model.warnings[0];
}

TEST_F(Heightmaps, PosXyMovesOnlyTheVisual)
{
  writeGrey8(file("peak.png"), 3, CORNER_PEAK);
  const std::string shape = "<uri>peak.png</uri><size>4 4 2</size><pos>3 -1 0.25</pos>";
  const LoadedModel collision = loadModel(world(shape));
  EXPECT_NEAR(collision.mesh.bounds().max().x(), 2.0, 1e-12);
  ASSERT_EQ(collision.warnings.size(), 1u);
  EXPECT_NE(collision.warnings[0].find("<pos> x y (3, -1) is ignored"), std::string::npos) << collision.warnings[0];

  ModelLoadOptions visual;
  visual.geometry_source = GeometrySource::VISUAL;
  const LoadedModel drawn = loadModel(world(shape, "0 0 0 0 0 0", "terrain", true), ModelPlacement(), visual);
  EXPECT_NEAR(drawn.mesh.bounds().max().x(), 5.0, 1e-12);
  EXPECT_NEAR(drawn.mesh.bounds().min().y(), -3.0, 1e-12);
  EXPECT_TRUE(drawn.warnings.empty());
}

TEST_F(Heightmaps, ModelUriIsResolvedThroughGazeboModelPath)
{
  writeGrey8(file("models/hill/materials/textures/heightmap.png"), 3, CORNER_PEAK);
  const char* previous = std::getenv("GAZEBO_MODEL_PATH");
  const std::string saved = previous != nullptr ? previous : "";
  setenv("GAZEBO_MODEL_PATH", temp_.file("models").c_str(), 1);
  const std::string path = world("<uri>model://hill/materials/textures/heightmap.png</uri><size>4 4 2</size>");
  std::size_t triangles = 0;
  EXPECT_NO_THROW(triangles = loadModel(path).mesh.size());
  EXPECT_EQ(triangles, 66u);
  if (previous != nullptr)
    setenv("GAZEBO_MODEL_PATH", saved.c_str(), 1);
  else
    unsetenv("GAZEBO_MODEL_PATH");
}

// ------------------------------------------------------------------------- bad files

TEST_F(Heightmaps, ImageThatIsNotSquareTwoToTheNPlusOneIsRefusedNamingTheModel)
{
  writePng(file("wide.png"), 5, 3, 8, 0, std::vector<std::uint32_t>(15, 7));
  expectError(world("<uri>wide.png</uri>"),
              { "model 'terrain' link 'link' collision 'c'", "wide.png", "5 x 3 pixels", "2^n + 1" });
  writeGrey8(file("four.png"), 4, std::vector<std::uint32_t>(16, 7));
  expectError(world("<uri>four.png</uri>"), { "model 'terrain'", "4 x 4 pixels", "2^n + 1" });
}

TEST_F(Heightmaps, UnreadableOrMissingFilesAreRefusedNamingTheModel)
{
  std::ofstream(file("broken.png"), std::ios::binary) << "\x89PNG\r\n\x1a\n this is not a PNG";
  expectError(world("<uri>broken.png</uri>"), { "model 'terrain'", "broken.png", "GDAL cannot read" });
  expectError(world("<uri>model://no_such_terrain/heightmap.png</uri>"),
              { "model 'terrain'", "heightmap uri 'model://no_such_terrain/heightmap.png' cannot be resolved" });
  writePng(file("deep_rgb.png"), 3, 3, 16, 2, std::vector<std::uint32_t>(27, 1000));
  expectError(world("<uri>deep_rgb.png</uri>"), { "model 'terrain'", "48-bit colour" });
}

TEST_F(Heightmaps, BadDemsAndSizesAreRefusedNamingTheModel)
{
  writeDem(file("colour.tif"), 5, 5, 20.0, std::vector<float>(25, 1.0f), true, 3);
  expectError(world("<uri>colour.tif</uri>"), { "model 'terrain'", "3 bands", "exactly one band" });
  writeDem(file("nowhere.tif"), 5, 5, 20.0, std::vector<float>(25, 1.0f), false);
  expectError(world("<uri>nowhere.tif</uri>"), { "model 'terrain'", "no georeference" });
  writeGrey8(file("grey.png"), 3, CORNER_PEAK);
  expectError(world("<uri>grey.png</uri><size>4 4 -2</size>"), { "model 'terrain'", "size (4, 4, -2)" });
}

}  // namespace
}  // namespace map_builder::core
