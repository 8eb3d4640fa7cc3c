#include "map_builder/core/model_loader.h"

#include "loaders_internal.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace map_builder::core
{
namespace
{
/// Beyond this a coordinate is a unit or data error, not a building [m].
constexpr double MAX_ABS_COORDINATE_M = 1e9;

std::string lower(std::string text)
{
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
  return text;
}

bool endsWith(const std::string& text, const std::string& suffix)
{
  return text.size() >= suffix.size() && text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string formatNumber(double value)
{
  std::ostringstream out;
  out.precision(9);
  out << value;
  return out.str();
}

/// Checks what can be checked before a parser sees the file and returns its first bytes.
std::string checkFileAndReadHead(const std::string& path)
{
  namespace fs = std::filesystem;
  std::error_code error;
  const fs::file_status status = fs::status(path, error);
  if (path.empty() || !fs::exists(status))
  {
    throw detail::modelLoadError(path, "the file does not exist");
  }
  if (fs::is_directory(status))
  {
    throw detail::modelLoadError(path, "it is a directory, not a model file");
  }
  if (!fs::is_regular_file(status))
  {
    throw detail::modelLoadError(path, "it is not a regular file");
  }
  std::ifstream file(path, std::ios::binary);
  if (!file)
  {
    throw detail::modelLoadError(path, "the file cannot be opened for reading");
  }
  char head[16] = {};
  file.read(head, sizeof(head));
  const std::string bytes(head, static_cast<std::size_t>(file.gcount()));
  if (bytes.empty())
  {
    throw detail::modelLoadError(path, "the file is empty");
  }
  return bytes;
}

bool isVrml(const std::string& path, const std::string& head)
{
  const std::string name = lower(path);
  for (const char* ext : {".wrl", ".vrml", ".wrz", ".wrl.gz", ".vrml.gz"})
  {
    if (endsWith(name, ext))
    {
      return true;
    }
  }
  // A VRML file under another name: assimp would not read it anyway.
  return head.compare(0, 5, "#VRML") == 0;
}

void checkPlacement(const std::string& path, const ModelPlacement& placement)
{
  if (!std::isfinite(placement.scale) || placement.scale <= 0.0)
  {
    throw detail::modelLoadError(path, "model_scale " + formatNumber(placement.scale) +
                                           " is not a finite number > 0");
  }
  static const char* const POSE_NAMES[6] = {"x", "y", "z", "roll", "pitch", "yaw"};
  for (int i = 0; i < 6; ++i)
  {
    if (!std::isfinite(placement.pose[i]))
    {
      throw detail::modelLoadError(path, std::string("model_pose ") + POSE_NAMES[i] + " = " +
                                             formatNumber(placement.pose[i]) + " is not finite");
    }
  }
}

void checkCoordinates(const std::string& path, const TriangleMesh& mesh)
{
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
  {
    for (int v = 0; v < 3; ++v)
    {
      const Eigen::Vector3d& p = mesh.triangles[t][v];
      const bool finite = p.allFinite();
      if (!finite || p.cwiseAbs().maxCoeff() > MAX_ABS_COORDINATE_M)
      {
        throw detail::modelLoadError(
            path, "triangle " + std::to_string(t) + " has the vertex (" + formatNumber(p.x()) + ", " +
                      formatNumber(p.y()) + ", " + formatNumber(p.z()) + ") m after placement: " +
                      (finite ? "a coordinate beyond +-1e9 m" : "a non-finite coordinate"));
      }
    }
  }
}

}  // namespace

namespace detail
{
ModelLoadError modelLoadError(const std::string& path, const std::string& reason)
{
  return ModelLoadError("Cannot load model \"" + path + "\": " + reason);
}

}  // namespace detail

LoadedModel loadModel(const std::string& path, const ModelPlacement& placement)
{
  checkPlacement(path, placement);
  const std::string head = checkFileAndReadHead(path);

  LoadedModel model;
  model.path = path;
  model.name = modelNameFromPath(path);
  model.mesh = isVrml(path, head) ? detail::loadVrml(path, model.format) : detail::loadWithAssimp(path, model.format);
  if (model.mesh.empty())
  {
    throw detail::modelLoadError(path, "it contains no geometry (no triangles; points and lines are ignored)");
  }

  const bool identity = placement.scale == 1.0 &&
                        std::all_of(placement.pose, placement.pose + 6, [](double value) { return value == 0.0; });
  if (!identity)
  {
    const Eigen::Affine3d pose = poseFromXYZRPY(placement.pose[0], placement.pose[1], placement.pose[2],
                                                placement.pose[3], placement.pose[4], placement.pose[5]);
    model.mesh.transform(pose * Eigen::Scaling(placement.scale));
  }
  checkCoordinates(path, model.mesh);
  model.degenerate_triangles = model.mesh.degenerateCount();
  return model;
}

std::string modelNameFromPath(const std::string& path)
{
  std::string file = std::filesystem::path(path).filename().string();
  if (endsWith(lower(file), ".gz"))
  {
    file.resize(file.size() - 3);
  }
  return std::filesystem::path(file).stem().string();
}

std::string LoadedModel::summary() const
{
  std::ostringstream out;
  out << path << ": " << format << ", " << mesh.size() << " triangles (" << degenerate_triangles << " degenerate)";
  if (!mesh.empty())
  {
    const Eigen::AlignedBox3d box = mesh.bounds();
    out.precision(6);
    out << ", bounds x [" << box.min().x() << ", " << box.max().x() << "] y [" << box.min().y() << ", "
        << box.max().y() << "] z [" << box.min().z() << ", " << box.max().z() << "] m";
  }
  return out.str();
}

}  // namespace map_builder::core