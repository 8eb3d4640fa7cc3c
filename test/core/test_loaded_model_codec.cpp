// The LoadedModel codec (loaded_model_codec.h): a round trip keeps every field bit for bit, and
// every malformed input — each truncation, a bad magic or version, a count larger than the bytes,
// leftover bytes — is refused with the field named, never read past its end.

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "map_builder/io/loaded_model_codec.h"
#include "map_builder/util/errors.h"

namespace map_builder::core
{
namespace
{
LoadedModel sampleModel()
{
  LoadedModel model;
  model.path = "worlds/room.world";
  model.name = "room";
  model.format = "SDF 1.6 (sdformat 12.3.0), collision geometry";
  model.degenerate_triangles = 1;
  model.mesh.triangles.push_back({ Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0) });
  model.mesh.triangles.push_back({ Eigen::Vector3d(-0.0, 1e-300, std::numeric_limits<double>::quiet_NaN()),
                                   Eigen::Vector3d(0.1, 0.2, 0.3), Eigen::Vector3d(0.1, 0.2, 0.3) });
  InfinitePlane plane;
  plane.point = Eigen::Vector3d(0, 0, -0.25);
  plane.source = "model 'ground_plane' link 'link' collision 'collision'";
  model.planes.push_back(plane);
  model.excluded_models = { "robot", "robot::arm" };
  model.warnings = { "worlds/room.world: a warning", std::string("with a \0 byte", 13) };
  model.stages = { { "parse", 1.5, "sdformat 12.3.0, 3 SDF files" }, { "triangles", 0.25, "" } };
  model.load_seconds = 1.75;
  return model;
}

bool sameBits(double a, double b)
{
  return std::memcmp(&a, &b, sizeof(a)) == 0;
}

TEST(LoadedModelCodec, RoundTripKeepsEveryFieldBitForBit)
{
  const LoadedModel model = sampleModel();
  const std::string bytes = encodeLoadedModel(model);
  const LoadedModel back = decodeLoadedModel(bytes.data(), bytes.size(), "test");
  EXPECT_EQ(back.path, model.path);
  EXPECT_EQ(back.name, model.name);
  EXPECT_EQ(back.format, model.format);
  EXPECT_EQ(back.degenerate_triangles, model.degenerate_triangles);
  ASSERT_EQ(back.mesh.size(), model.mesh.size());
  for (std::size_t t = 0; t < model.mesh.size(); ++t)
    for (int v = 0; v < 3; ++v)
      for (int a = 0; a < 3; ++a)
        EXPECT_TRUE(sameBits(back.mesh.triangles[t][v][a], model.mesh.triangles[t][v][a])) << t << " " << v << " " << a;
  ASSERT_EQ(back.planes.size(), 1u);
  EXPECT_EQ(back.planes[0].point, model.planes[0].point);
  EXPECT_EQ(back.planes[0].normal, model.planes[0].normal);
  EXPECT_EQ(back.planes[0].source, model.planes[0].source);
  EXPECT_EQ(back.excluded_models, model.excluded_models);
  EXPECT_EQ(back.warnings, model.warnings);
  ASSERT_EQ(back.stages.size(), 2u);
  EXPECT_EQ(back.stages[1].name, "triangles");
  EXPECT_EQ(back.stages[0].seconds, 1.5);
  EXPECT_EQ(back.stages[0].detail, model.stages[0].detail);
  EXPECT_EQ(back.load_seconds, 1.75);
  EXPECT_EQ(encodeLoadedModel(back), bytes);
  // The layout's head: magic, version, then the path's byte count and bytes.
  EXPECT_EQ(bytes.substr(0, 4), "MBLM");
  EXPECT_EQ(bytes.substr(4, 4), std::string("\x01\x00\x00\x00", 4));
  EXPECT_EQ(bytes.substr(8, 8), std::string("\x11\0\0\0\0\0\0\0", 8));
  EXPECT_EQ(bytes.substr(16, 17), model.path);
}

TEST(LoadedModelCodec, EveryTruncationIsRefused)
{
  const std::string bytes = encodeLoadedModel(sampleModel());
  for (std::size_t size = 0; size < bytes.size(); ++size)
  {
    const std::string cut = bytes.substr(0, size);
    EXPECT_THROW(decodeLoadedModel(cut.data(), cut.size(), "cut"), MapBuilderError) << size << " bytes";
  }
}

TEST(LoadedModelCodec, MalformedHeadsCountsAndTailsAreNamed)
{
  const std::string bytes = encodeLoadedModel(sampleModel());
  auto message = [](const std::string& input)
  {
    try
    {
      decodeLoadedModel(input.data(), input.size(), "model.bin");
    }
    catch (const MapBuilderError& e)
    {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  std::string other = bytes;
  other[0] = 'X';
  EXPECT_EQ(message(other), "model.bin: not a loaded model (no \"MBLM\" at its start)");
  other = bytes;
  other[4] = 2;
  EXPECT_EQ(message(other), "model.bin: loaded model version 2, this map_builder reads version 1");
  EXPECT_EQ(message(bytes + "x"), "model.bin: 1 bytes after the last field");

  // A triangle count of 2^60: refused before anything is allocated for it.
  const LoadedModel empty_model;
  std::string huge = encodeLoadedModel(empty_model);
  const std::size_t count_at = 8 + 3 * 8 + 8;  // magic, version, three empty strings, degenerate count
  for (int b = 0; b < 8; ++b)
    huge[count_at + std::size_t(b)] = char(b == 7 ? 0x10 : 0);
  EXPECT_EQ(message(huge).rfind("model.bin: triangles: 1152921504606846976 items of at least 72 bytes each", 0), 0u)
      << message(huge);
}

}  // namespace
}  // namespace map_builder::core
