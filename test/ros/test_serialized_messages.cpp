// The messages serialised straight from the maps must be byte for byte what roscpp makes of the
// message structs a subscriber receives, built here independently from the grid, cell by cell.

#include "map_builder/core/dense_grid.h"
#include "map_builder/core/errors.h"
#include "map_builder/core/octomap_conversion.h"
#include "map_builder/ros/serialized_messages.h"
#include "map_builder/ros/set_grid_messages.h"

#include "../core/test_helpers.h"

#include <geometry_msgs/PointStamped.h>
#include <gtest/gtest.h>
#include <map_builder/Grid3D.h>
#include <nav_msgs/MapMetaData.h>
#include <octomap_msgs/Octomap.h>
#include <visualization_msgs/MarkerArray.h>

#include <cstring>
#include <string>
#include <vector>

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

/// The marker array rviz should get for testGrid(), written out by hand from the grid's drawing.
visualization_msgs::MarkerArray expectedMarkers(const std_msgs::Header& header)
{
  visualization_msgs::MarkerArray array;
  visualization_msgs::Marker clear;
  clear.header = header;
  clear.action = visualization_msgs::Marker::DELETEALL;
  array.markers.push_back(clear);
  // nz = 4: layer k has t = k / 3; blue (0, 0, 1) at 0, green at 1/2, red (1, 0, 0) at 1.
  const std_msgs::ColorRGBA layer_color[4] = { color(0, 0, 1), color(0, 2.0f / 3.0f, 1.0f / 3.0f),
                                               color(1.0f / 3.0f, 2.0f / 3.0f, 0), color(1, 0, 0) };
  for (int k = 1; k <= 3; ++k)
  {
    visualization_msgs::Marker cubes;
    cubes.header = header;
    cubes.ns = "occupied_cells";
    cubes.id = k;
    cubes.type = visualization_msgs::Marker::CUBE_LIST;
    cubes.action = visualization_msgs::Marker::ADD;
    cubes.pose.orientation.w = 1.0;
    cubes.scale.x = cubes.scale.y = cubes.scale.z = 0.25;
    cubes.color = layer_color[k];
    const double z = (k - 1 + 0.5) * 0.25;  // LO = 1: layer 1 is the first above the origin
    if (k == 3)
      cubes.points.push_back(point(5.5 * 0.25, 0.5 * 0.25, z));  // (5, 0, 3), before the block's row j = 1
    for (int j = 1; j <= 3; ++j)
      for (int i = 1; i <= 3; ++i)
        if (!(i == 2 && j == 2 && k == 2))  // the hidden centre
          cubes.points.push_back(point((i + 0.5) * 0.25, (j + 0.5) * 0.25, z));
    if (k == 1)
      cubes.points.push_back(point(5.5 * 0.25, 4.5 * 0.25, z));  // (5, 4, 1), after the block's rows
    array.markers.push_back(cubes);
  }
  return array;
}
}  // namespace

TEST(SerializedMessages, MarkersAreTheHandWrittenArrayByteForByte)
{
  const std_msgs::Header header = testHeader();
  const auto message = serializeOccupiedCellsMarkers(testGrid(), header);
  EXPECT_EQ(bytesOf(message), bytesOfStruct(expectedMarkers(header)));

  const auto array = deserialized(message);
  ASSERT_EQ(array.markers.size(), 4u);
  EXPECT_EQ(array.markers[1].points.size(), 10u);  // 9 block cells + (5, 4, 1)
  EXPECT_EQ(array.markers[2].points.size(), 8u);   // the block's middle layer without its centre
  EXPECT_EQ(array.markers[3].points.size(), 10u);
  EXPECT_TRUE(array.markers[2].colors.empty());
  EXPECT_EQ(array.markers[3].header.frame_id, "world");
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
  const auto array = deserialized(serializeOccupiedCellsMarkers(core::DenseGrid(smallSpec()), header));
  ASSERT_EQ(array.markers.size(), 1u);
  EXPECT_EQ(array.markers[0].action, visualization_msgs::Marker::DELETEALL);
  // So does a grid whose cells are missing (a spec but no data).
  core::DenseGrid no_cells(smallSpec());
  no_cells.cells().clear();
  EXPECT_EQ(deserialized(serializeOccupiedCellsMarkers(no_cells, header)).markers.size(), 1u);
}

TEST(SerializedMessages, FullGridShowsItsSurfaceOnly)
{
  core::DenseGrid grid(smallSpec());
  grid.cells().assign(grid.cells().size(), 1);
  const auto array = deserialized(serializeOccupiedCellsMarkers(grid, testHeader()));
  ASSERT_EQ(array.markers.size(), 5u);
  // Bottom and top layers whole (30 cells), the two middle layers their ring of 6x5 - 4x3 = 18.
  EXPECT_EQ(array.markers[1].points.size(), 30u);
  EXPECT_EQ(array.markers[2].points.size(), 18u);
  EXPECT_EQ(array.markers[3].points.size(), 18u);
  EXPECT_EQ(array.markers[4].points.size(), 30u);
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
  core::OctomapPayload binary_only = payload;
  binary_only.full.clear();
  EXPECT_THROW(serializeOctomap(binary_only, false, header), core::MapBuilderError);
}

TEST(SerializedMessages, SetGridMessagesCarryEveryMapOfTheBuild)
{
  // A 0.5 m cube from (0.3, 0.3, 0.3) in a 2 m grid of 0.25 m cells: cells 1..3 on each axis
  // (SPEC 2: a cell is occupied where the surface touches it).
  const core::TriangleMesh mesh = core::test::boxMesh(Eigen::Vector3d(0.3, 0.3, 0.3), Eigen::Vector3d(0.8, 0.8, 0.8));
  const core::GridSpec spec = core::test::makeSpec(0, 0, 0, 0.25, 8, 8, 8, 0);
  const std_msgs::Header header = testHeader();

  for (const bool markers : { true, false })
  {
    const SetGridMessages messages = buildSetGridMessages(mesh, spec, core::BuildOptions(), header, markers);
    ASSERT_TRUE(messages.maps);
    EXPECT_EQ(messages.maps->occupied_3d, 3u * 3u * 3u - 1u);  // the surface mode: the centre cell is inside
    EXPECT_EQ(deserialized(messages.grid_3d).data, messages.maps->grid.cells());
    EXPECT_EQ(messages.map.data.size(), 64u);
    EXPECT_EQ(messages.map.info.width, 8u);
    EXPECT_EQ(messages.map_offset.header.frame_id, "world");
    EXPECT_EQ(deserialized(messages.octomap_binary).data, messages.maps->octomap.binary);
    EXPECT_EQ(deserialized(messages.octomap_full).data, messages.maps->octomap.full);
    EXPECT_EQ(bool(messages.markers.bytes.buf), markers);
    if (markers)
    {
      EXPECT_EQ(deserialized(messages.markers).markers.size(), 1u + 3u);
    }
  }
}

}  // namespace map_builder

int main(int argc, char** argv)
{
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
