// A LoadedModel as bytes and back (the layout is in loaded_model_codec.h).

#include "map_builder/io/loaded_model_codec.h"

#include <cstring>

#include "map_builder/util/byte_io.h"
#include "map_builder/util/errors.h"

namespace map_builder::core
{
namespace
{
constexpr char MAGIC[4] = { 'M', 'B', 'L', 'M' };
constexpr std::size_t TRIANGLE_BYTES = 9 * 8;
constexpr bool LITTLE_ENDIAN_HOST = __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__;

// A triangle is nine contiguous doubles (Eigen's fixed-size vectors hold their coefficients and
// nothing else), so a little-endian host copies the triangles as one block.
static_assert(sizeof(Triangle) == TRIANGLE_BYTES, "a Triangle must be nine packed doubles");

void putVector(ByteWriter& out, const Eigen::Vector3d& v)
{
  for (int a = 0; a < 3; ++a)
    out.f64(v[a]);
}

Eigen::Vector3d getVector(ByteReader& in, const char* field)
{
  Eigen::Vector3d v;
  for (int a = 0; a < 3; ++a)
    v[a] = in.f64(field);
  return v;
}
}  // namespace

std::string encodeLoadedModel(const LoadedModel& model)
{
  std::string bytes;
  bytes.reserve(256 + model.mesh.size() * TRIANGLE_BYTES);
  ByteWriter out(bytes);
  out.bytes(MAGIC, sizeof(MAGIC));
  out.u32(LOADED_MODEL_CODEC_VERSION);
  out.string(model.path);
  out.string(model.name);
  out.string(model.format);
  out.u64(model.degenerate_triangles);
  out.u64(model.mesh.size());
  if (LITTLE_ENDIAN_HOST)
    out.bytes(model.mesh.triangles.data(), model.mesh.size() * TRIANGLE_BYTES);
  else
    for (const Triangle& triangle : model.mesh.triangles)
      for (const Eigen::Vector3d& vertex : triangle)
        putVector(out, vertex);
  out.u64(model.planes.size());
  for (const InfinitePlane& plane : model.planes)
  {
    putVector(out, plane.point);
    putVector(out, plane.normal);
    out.string(plane.source);
  }
  out.strings(model.excluded_models);
  out.strings(model.warnings);
  out.u64(model.stages.size());
  for (const LoadStage& stage : model.stages)
  {
    out.string(stage.name);
    out.f64(stage.seconds);
    out.string(stage.detail);
  }
  out.f64(model.load_seconds);
  return bytes;
}

LoadedModel decodeLoadedModel(const void* data, std::size_t size, const std::string& source)
{
  ByteReader in(data, size, source);
  if (std::memcmp(in.bytes("the magic", sizeof(MAGIC)), MAGIC, sizeof(MAGIC)) != 0)
    in.fail("not a loaded model (no \"MBLM\" at its start)");
  const std::uint32_t version = in.u32("the version");
  if (version != LOADED_MODEL_CODEC_VERSION)
    in.fail("loaded model version " + std::to_string(version) + ", this map_builder reads version " +
            std::to_string(LOADED_MODEL_CODEC_VERSION));

  LoadedModel model;
  model.path = in.string("path");
  model.name = in.string("name");
  model.format = in.string("format");
  model.degenerate_triangles = std::size_t(in.u64("degenerate_triangles"));
  const std::size_t triangles = in.count("triangles", TRIANGLE_BYTES);
  model.mesh.triangles.resize(triangles);
  if (LITTLE_ENDIAN_HOST)
  {
    const void* stored = in.bytes("triangles", triangles * TRIANGLE_BYTES);
    if (triangles > 0)  // an empty vector's data() may be null, which memcpy must not get
      std::memcpy(static_cast<void*>(model.mesh.triangles.data()), stored, triangles * TRIANGLE_BYTES);
  }
  else
    for (Triangle& triangle : model.mesh.triangles)
      for (Eigen::Vector3d& vertex : triangle)
        vertex = getVector(in, "a vertex");
  // A plane is six doubles and its source's byte count at least.
  model.planes.resize(in.count("planes", 7 * 8));
  for (InfinitePlane& plane : model.planes)
  {
    plane.point = getVector(in, "a plane's point");
    plane.normal = getVector(in, "a plane's normal");
    plane.source = in.string("a plane's source");
  }
  model.excluded_models = in.strings("excluded_models");
  model.warnings = in.strings("warnings");
  model.stages.resize(in.count("stages", 3 * 8));
  for (LoadStage& stage : model.stages)
  {
    stage.name = in.string("a stage's name");
    stage.seconds = in.f64("a stage's seconds");
    stage.detail = in.string("a stage's detail");
  }
  model.load_seconds = in.f64("load_seconds");
  if (in.left() != 0)
    in.fail(std::to_string(in.left()) + " bytes after the last field");
  return model;
}

}  // namespace map_builder::core
