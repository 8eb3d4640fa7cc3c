#include "case_export.h"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <filesystem>
#include <fstream>

#include "json_report.h"
#include "map_builder/geometry/grid_spec.h"
#include "map_builder/util/errors.h"

namespace map_builder::bench
{
namespace fs = std::filesystem;
namespace mb = map_builder::core;

namespace
{
void writeBinary(std::ofstream& out, const void* data, std::size_t size)
{
  out.write(static_cast<const char*>(data), std::streamsize(size));
}

/// Binary little-endian PLY, a vertex per triangle corner (double precision), faces 3 indices.
void writePly(const std::string& path, const Case& c)
{
  const mb::TriangleMesh& mesh = *c.mesh;
  std::ofstream out(path, std::ios::binary);
  out << "ply\nformat binary_little_endian 1.0\ncomment map_builder_bench case " << c.id << "\nelement vertex "
      << 3 * mesh.size() << "\nproperty double x\nproperty double y\nproperty double z\nelement face " << mesh.size()
      << "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const mb::Triangle& triangle : mesh.triangles)
  {
    for (const Eigen::Vector3d& vertex : triangle)
    {
      const double xyz[3] = { vertex.x(), vertex.y(), vertex.z() };
      writeBinary(out, xyz, sizeof(xyz));
    }
  }
  for (std::size_t t = 0; t < mesh.size(); ++t)
  {
    const std::uint8_t three = 3;
    const std::int32_t indices[3] = { std::int32_t(3 * t), std::int32_t(3 * t + 1), std::int32_t(3 * t + 2) };
    writeBinary(out, &three, 1);
    writeBinary(out, indices, sizeof(indices));
  }
  out.flush();
  if (!out)
  {
    throw mb::MapBuilderError("cannot write '" + path + "'");
  }
}
}  // namespace

std::string exportCase(const std::string& dir, const CaseResult& r, const mb::DenseGrid* grid)
{
  std::string file = r.c.id;
  auto unsafe = [](char ch) { return !(std::isalnum((unsigned char)ch) || ch == '-' || ch == '_' || ch == '.'); };
  std::replace_if(file.begin(), file.end(), unsafe, '_');
  const fs::path base = fs::path(dir) / file;
  writePly(base.string() + ".ply", r.c);
  if (grid)
  {
    std::ofstream occ(base.string() + ".occ", std::ios::binary);
    writeBinary(occ, grid->cells().data(), grid->cells().size());
  }
  Json object = Json::object();
  object["id"] = r.c.id;
  object["model"] = r.c.model;
  object["ply"] = file + ".ply";
  object["occupancy"] = grid ? file + ".occ" : "";
  object["triangles"] = std::uint64_t(r.c.mesh->size());
  object["cell_size"] = jsonNumber(r.c.cell_m);
  object["spec"] = specJson(r.c.spec);
  object["min_bound"] = vectorJson(mb::gridMin(r.c.spec));
  object["max_bound"] = vectorJson(mb::gridMax(r.c.spec));
  object["cells"] = r.cells;
  object["occupied_3d"] = r.occupied_3d;
  object["fast_seconds"] = jsonNumber(r.fast.median());
  object["fast_1thread_seconds"] = jsonNumber(r.fast_1thread.median());
  std::ofstream json(base.string() + ".json");
  json << jsonText(object);
  return file + ".json";
}

std::string exportManifest(const std::vector<std::string>& manifest, int threads)
{
  Json json = Json::object();
  json["threads"] = threads;
  json["cases"] = manifest;
  return jsonText(json);
}

}  // namespace map_builder::bench
