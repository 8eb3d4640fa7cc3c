// The messages serialised straight from the maps must be byte for byte what roscpp makes of the
// message structs a subscriber receives, built here independently from the grid, cell by cell.

#include <geometry_msgs/PointStamped.h>
#include <gtest/gtest.h>
#include <map_builder/Grid3D.h>
#include <nav_msgs/MapMetaData.h>
#include <octomap_msgs/Octomap.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <cstring>
#include <string>
#include <tuple>
#include <vector>

#include "../core/test_helpers.h"
#include "map_builder/geometry/dense_grid.h"
#include "map_builder/octomap/octomap_conversion.h"
#include "map_builder/ros/serialized_messages.h"
#include "map_builder/ros/set_grid_messages.h"
#include "map_builder/util/errors.h"

namespace map_builder
{
namespace
{
std_msgs::Header testHeader()
{
  std_msgs::Header header;
  header.seq = 7;
  header.stamp = ros::Time(1700000000, 250);
  header.frame_id = "world";
  return header;
}

// Origin 0 and g = 0.25 make every centre (n + 0.5) * 0.25 exact.
core::GridSpec smallSpec()
{
  return core::test::makeSpec(0, 0, 0, 0.25, 6, 5, 3, 1);
}

/// A solid 3 x 3 x 3 block (its centre cell hidden by six occupied neighbours), a cell on the grid's
/// faces, a lone cell on the top layer. Layer 0 is left empty.
core::DenseGrid testGrid()
{
  core::DenseGrid grid(smallSpec());
  for (int k = 1; k <= 3; ++k)
    for (int j = 1; j <= 3; ++j)
      for (int i = 1; i <= 3; ++i)
        grid.set(i, j, k, 1);
  grid.set(5, 4, 1, 1);
  grid.set(5, 0, 3, 1);
  return grid;
}

std::vector<std::uint8_t> bytesOf(const ros::SerializedMessage& message)
{
  return std::vector<std::uint8_t>(message.buf.get(), message.buf.get() + message.num_bytes);
}

template <class M>
std::vector<std::uint8_t> bytesOf(const Serialized<M>& message)
{
  return bytesOf(message.bytes);
}

template <class M>
std::vector<std::uint8_t> bytesOfStruct(const M& message)
{
  return bytesOf(ros::serialization::serializeMessage(message));
}

template <class M>
M deserialized(const Serialized<M>& message)
{
  M out;
  ros::serialization::deserializeMessage(message.bytes, out);
  return out;
}

geometry_msgs::Point point(double x, double y, double z)
{
  geometry_msgs::Point p;
  p.x = x;
  p.y = y;
  p.z = z;
  return p;
}

std_msgs::ColorRGBA color(float r, float g, float b)
{
  std_msgs::ColorRGBA c;
  c.r = r;
  c.g = g;
  c.b = b;
  c.a = 1.0f;
  return c;
}

/// Marker `m` of `array` with its points sorted (the walk writes them in the tree's order).
visualization_msgs::Marker sortedPoints(visualization_msgs::Marker marker)
{
  std::sort(marker.points.begin(), marker.points.end(),
            [](const geometry_msgs::Point& a, const geometry_msgs::Point& b)
            { return std::tie(a.z, a.y, a.x) < std::tie(b.z, b.y, b.x); });
  return marker;
}

visualization_msgs::Marker cubeList(const std_msgs::Header& header, int id, double size, const std_msgs::ColorRGBA& c)
{
  visualization_msgs::Marker cubes;
  cubes.header = header;
  cubes.ns = "occupied_cells";
  cubes.id = id;
  cubes.type = visualization_msgs::Marker::CUBE_LIST;
  cubes.action = visualization_msgs::Marker::ADD;
  cubes.pose.orientation.w = 1.0;
  cubes.scale.x = cubes.scale.y = cubes.scale.z = size;
  cubes.color = c;
  return cubes;
}

/**
 * The marker array rviz should get for testGrid(), worked out by hand. OctoMap keys: x = i + 32768,
 * y = j + 32768, z = k - 1 + 32768 (LO = 1). Of the 3^3 block (i, j, k in [1, 3]) the 2^3 cells
 * i, j in {2, 3}, k in {1, 2} fill one key-aligned level-1 node: one cube of 0.5 m centred at
 * (0.75, 0.75, 0.25). The block's other 19 cells and the two lone cells are cubes of 0.25 m. One
 * CUBE_LIST per level and z: ids 32768 + (k - 1) for the cells, 65536 + 16384 for the big cube.
 * Colours run from the z key of layer 0 (32767) to that of layer 3 (32770): t = 1/3, 2/3, 1 for the
 * cell layers, (32768.5 - 32767) / 3 = 1/2 for the big cube's centre.
 */
visualization_msgs::MarkerArray expectedMarkers(const std_msgs::Header& header)
{
  visualization_msgs::MarkerArray array;
  visualization_msgs::Marker clear;
  clear.header = header;
  clear.action = visualization_msgs::Marker::DELETEALL;
  array.markers.push_back(clear);
  const std_msgs::ColorRGBA layer_color[4] = { color(0, 0, 1), color(0, 2.0f / 3.0f, 1.0f / 3.0f),
                                               color(1.0f / 3.0f, 2.0f / 3.0f, 0), color(1, 0, 0) };
  for (int k = 1; k <= 3; ++k)
  {
    visualization_msgs::Marker cubes = cubeList(header, 32768 + k - 1, 0.25, layer_color[k]);
    const double z = (k - 1 + 0.5) * 0.25;
    for (int j = 1; j <= 3; ++j)
      for (int i = 1; i <= 3; ++i)
        if (!(i >= 2 && j >= 2 && k <= 2))  // inside the big cube
          cubes.points.push_back(point((i + 0.5) * 0.25, (j + 0.5) * 0.25, z));
    if (k == 1)
      cubes.points.push_back(point(5.5 * 0.25, 4.5 * 0.25, z));
    if (k == 3)
      cubes.points.push_back(point(5.5 * 0.25, 0.5 * 0.25, z));
    array.markers.push_back(sortedPoints(cubes));
  }
  visualization_msgs::Marker big = cubeList(header, 65536 + 16384, 0.5, color(0, 1, 0));
  big.points.push_back(point(0.75, 0.75, 0.25));
  array.markers.push_back(big);
  return array;
}

Serialized<visualization_msgs::MarkerArray> markersOf(const core::DenseGrid& grid, const std_msgs::Header& header,
                                                      std::uint64_t max_cubes = 1000000)
{
  const core::OctomapPayload payload = core::serializeOctomap(grid, true, false, 1);
  return serializeOccupiedCellsMarkers(core::OccupiedCubes(payload, max_cubes, core::gridZKeys(grid.spec())),
                                       grid.spec(), header);
}
}  // namespace

TEST(SerializedMessages, MarkersAreTheHandWorkedCubes)
{
  const std_msgs::Header header = testHeader();
  const auto message = markersOf(testGrid(), header);
  // What roscpp makes of the struct a subscriber deserialises is the same bytes.
  visualization_msgs::MarkerArray array = deserialized(message);
  EXPECT_EQ(bytesOf(message), bytesOfStruct(array));
  ASSERT_EQ(array.markers.size(), 5u);
  EXPECT_EQ(array.markers[1].points.size(), 6u);   // k = 1: 9 - 4 block cells + (5, 4, 1)
  EXPECT_EQ(array.markers[2].points.size(), 5u);   // k = 2: 9 - 4
  EXPECT_EQ(array.markers[3].points.size(), 10u);  // k = 3: 9 + (5, 0, 3)
  EXPECT_TRUE(array.markers[2].colors.empty());
  EXPECT_EQ(array.markers[3].header.frame_id, "world");
  for (visualization_msgs::Marker& marker : array.markers)
    marker = sortedPoints(marker);
  EXPECT_EQ(bytesOfStruct(array), bytesOfStruct(expectedMarkers(header)));
}

TEST(SerializedMessages, PublishSendsTheBufferAsItIs)
{
  // What Publisher::publish() calls for the bytes it sends and latches: the same buffer, no copy.
  const auto message = serializeGrid3D(testGrid(), testHeader());
  const ros::SerializedMessage sent = ros::serialization::serializeMessage(message);
  EXPECT_EQ(sent.buf.get(), message.bytes.buf.get());
  EXPECT_EQ(sent.num_bytes, message.bytes.num_bytes);
  EXPECT_STREQ(ros::message_traits::md5sum(message), ros::message_traits::md5sum<map_builder::Grid3D>());
  EXPECT_STREQ(ros::message_traits::datatype(message), "map_builder/Grid3D");
}

TEST(SerializedMessages, EmptyGridGivesOnlyTheDeleteAllMarker)
{
  const std_msgs::Header header = testHeader();
  const auto array = deserialized(markersOf(core::DenseGrid(smallSpec()), header));
  ASSERT_EQ(array.markers.size(), 1u);
  EXPECT_EQ(array.markers[0].action, visualization_msgs::Marker::DELETEALL);
}

TEST(SerializedMessages, FullGridIsOneBigCube)
{
  // 8^3 cells from the origin are one key-aligned level-3 node: one cube of 8 * 0.25 m.
  core::DenseGrid grid(core::test::makeSpec(0, 0, 0, 0.25, 8, 8, 8, 0));
  grid.cells().assign(grid.cells().size(), 1);
  const auto array = deserialized(markersOf(grid, testHeader()));
  ASSERT_EQ(array.markers.size(), 2u);
  EXPECT_EQ(array.markers[1].id, 3 * 65536 + (32768 >> 3));
  EXPECT_EQ(array.markers[1].scale.x, 2.0);
  ASSERT_EQ(array.markers[1].points.size(), 1u);
  EXPECT_EQ(array.markers[1].points[0].x, 1.0);
  EXPECT_EQ(array.markers[1].points[0].z, 1.0);
}

TEST(SerializedMessages, MergedMarkersFitTheLimit)
{
  // testGrid()'s 22 cubes do not fit in 4: merged at level 2 (1 m cubes of 4 cells) they do.
  const auto array = deserialized(markersOf(testGrid(), testHeader(), 4));
  std::size_t cubes = 0;
  for (std::size_t m = 1; m < array.markers.size(); ++m)
  {
    cubes += array.markers[m].points.size();
    EXPECT_GE(array.markers[m].scale.x, 1.0);
  }
  EXPECT_LE(cubes, 4u);
  EXPECT_GE(cubes, 1u);
}

TEST(SerializedMessages, Grid3DIsTheMessageStructByteForByte)
{
  const std_msgs::Header header = testHeader();
  const core::DenseGrid grid = testGrid();
  map_builder::Grid3D expected;
  expected.header = header;
  expected.spec.grid_size = 0.25;
  expected.spec.grid_number_x = 6;
  expected.spec.grid_number_y = 5;
  expected.spec.grid_number_z_hi = 3;
  expected.spec.grid_number_z_lo = 1;
  expected.data.assign(6 * 5 * 4, 0);
  for (int k = 0; k < 4; ++k)
    for (int j = 0; j < 5; ++j)
      for (int i = 0; i < 6; ++i)
        expected.data[i + 6 * (j + 5 * k)] = grid.occupied(i, j, k) ? 1 : 0;
  const auto message = serializeGrid3D(grid, header);
  EXPECT_EQ(bytesOf(message), bytesOfStruct(expected));
  EXPECT_EQ(deserialized(message).data[1 + 6 * (1 + 5 * 1)], 1);

  // With headroom for the header the message is written around the grid's own cells, once; a
  // second message of the same grid is a copy, so the first keeps its header.
  core::DenseGrid in_place(grid.spec(), grid3DHeadroom(header));
  std::copy(grid.cells().begin(), grid.cells().end(), in_place.cells().begin());
  const auto around = serializeGrid3D(in_place, header);
  EXPECT_EQ(bytesOf(around), bytesOfStruct(expected));
  EXPECT_EQ(around.bytes.buf.get() + grid3DHeadroom(header), in_place.cells().data());
  std_msgs::Header other = header;
  other.seq = 99;
  const auto second = serializeGrid3D(in_place, other);
  EXPECT_NE(second.bytes.buf.get() + grid3DHeadroom(header), in_place.cells().data());
  EXPECT_EQ(bytesOf(around), bytesOfStruct(expected));
  expected.header = other;
  EXPECT_EQ(bytesOf(second), bytesOfStruct(expected));
  // Too little headroom (another header's) also means a copy.
  core::DenseGrid small_room(grid.spec(), grid3DHeadroom(header) - 1);
  EXPECT_NE(serializeGrid3D(small_room, header).bytes.buf.get() + grid3DHeadroom(header) - 1,
            small_room.cells().data());
}

TEST(SerializedMessages, OctomapIsTheMessageStructByteForByte)
{
  const std_msgs::Header header = testHeader();
  const core::OctomapPayload payload = core::serializeOctomap(testGrid(), true, true, 1);
  for (const bool binary : { true, false })
  {
    octomap_msgs::Octomap expected;
    expected.header = header;
    expected.binary = binary;
    expected.id = "OcTree";
    expected.resolution = 0.25;
    expected.data = binary ? payload.binary : payload.full;
    EXPECT_EQ(bytesOf(serializeOctomap(payload, binary, header)), bytesOfStruct(expected)) << "binary " << binary;
  }
  // In place around payloads with headroom for the header: the same bytes, in the payloads' memory.
  core::OctomapHeadroom headroom;
  headroom.binary = headroom.full = octomapHeadroom(header);
  const core::OctomapPayload roomy = core::serializeOctomap(testGrid(), true, true, 1, headroom);
  for (const bool binary : { true, false })
  {
    const auto message = serializeOctomap(roomy, binary, header);
    EXPECT_EQ(message.bytes.buf.get() + octomapHeadroom(header),
              reinterpret_cast<const std::uint8_t*>((binary ? roomy.binary : roomy.full).data()));
    EXPECT_EQ(bytesOf(message), bytesOf(serializeOctomap(payload, binary, header))) << "binary " << binary;
  }
  core::OctomapPayload binary_only = payload;
  binary_only.full.clear();
  EXPECT_THROW(serializeOctomap(binary_only, false, header), core::MapBuilderError);
}

TEST(SerializedMessages, SetGridMessagesCarryEveryMapOfTheBuild)
{
  // A 0.5 m cube from (0.3, 0.3, 0.3) in a 2 m grid of 0.25 m cells: cells 1..3 on each axis
  // (doc/contract.md section 2: a cell is occupied where the surface touches it).
  const core::TriangleMesh mesh = core::test::boxMesh(Eigen::Vector3d(0.3, 0.3, 0.3), Eigen::Vector3d(0.8, 0.8, 0.8));
  const core::GridSpec spec = core::test::makeSpec(0, 0, 0, 0.25, 8, 8, 8, 0);
  const std_msgs::Header header = testHeader();

  for (const bool markers : { true, false })
  {
    const SetGridMessages messages = buildSetGridMessages(mesh, spec, core::BuildOptions(), header, markers, 1000);
    ASSERT_TRUE(messages.maps);
    EXPECT_EQ(messages.maps->occupied_3d, 3u * 3u * 3u - 1u);  // the surface mode: the centre cell is inside
    EXPECT_EQ(deserialized(messages.grid_3d).data, messages.maps->grid.cells());
    EXPECT_EQ(messages.map.data.size(), 64u);
    EXPECT_EQ(messages.map.info.width, 8u);
    EXPECT_EQ(messages.map_offset.header.frame_id, "world");
    EXPECT_EQ(deserialized(messages.octomap_binary).data, messages.maps->octomap.binary);
    EXPECT_EQ(deserialized(messages.octomap_full).data, messages.maps->octomap.full);
    // The large messages share the maps' memory: written around the grid and the payloads.
    EXPECT_EQ(messages.grid_3d.bytes.buf.get() + grid3DHeadroom(header), messages.maps->grid.cells().data());
    EXPECT_EQ(messages.octomap_binary.bytes.buf.get() + octomapHeadroom(header),
              reinterpret_cast<const std::uint8_t*>(messages.maps->octomap.binary.data()));
    EXPECT_EQ(messages.octomap_full.bytes.buf.get() + octomapHeadroom(header),
              reinterpret_cast<const std::uint8_t*>(messages.maps->octomap.full.data()));
    EXPECT_EQ(bool(messages.markers.bytes.buf), markers);
    if (markers)
    {
      // No 2^3 block of the shell is full (the centre cell is free): 26 cubes in 3 layers.
      EXPECT_EQ(deserialized(messages.markers).markers.size(), 1u + 3u);
      EXPECT_EQ(messages.marker_cubes, 26u);
      EXPECT_EQ(messages.marker_leaves, 26u);
      EXPECT_EQ(messages.marker_min_level, 0u);
    }
  }
  // With room for 5 cubes only they merge: the 26 cells lie in the eight level-1 nodes around
  // (2, 2, 2) (keys 32768 + {0..3}), and in one level-2 node: 1 cube of 1 m.
  const SetGridMessages merged = buildSetGridMessages(mesh, spec, core::BuildOptions(), header, true, 5);
  EXPECT_EQ(merged.marker_min_level, 2u);
  EXPECT_EQ(merged.marker_cubes, 1u);
  EXPECT_EQ(merged.marker_leaves, 26u);
  const auto array = deserialized(merged.markers);
  ASSERT_EQ(array.markers.size(), 2u);
  EXPECT_EQ(array.markers[1].scale.x, 1.0);
  ASSERT_EQ(array.markers[1].points.size(), 1u);
  EXPECT_EQ(array.markers[1].points[0].x, 0.5);
}

}  // namespace map_builder

int main(int argc, char** argv)
{
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
