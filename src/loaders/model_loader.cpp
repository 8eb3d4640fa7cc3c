#include "map_builder/loaders/model_loader.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <new>
#include <string>
#include <vector>

#include "loaders/gazebo/internal/gazebo_paths.h"
#include "loaders/gazebo/internal/sdf_loader.h"
#include "loaders/internal/load_inputs.h"
#include "loaders/internal/loaders_internal.h"
#include "loaders/urdf/internal/urdf_loader.h"
#include "map_builder/util/text.h"
#include "map_builder/util/timing.h"

namespace map_builder::core
{
namespace
{
/// Beyond this a coordinate is a unit or data error, not a building [m].
constexpr double MAX_ABS_COORDINATE_M = 1e9;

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
    throw detail::modelLoadError(path, detail::notARegularFile(path));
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
  const std::string name = toLower(path);
  for (const char* ext : { ".wrl", ".vrml", ".wrz", ".wrl.gz", ".vrml.gz" })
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
    throw detail::modelLoadError(path,
                                 "model_scale " + detail::number(placement.scale) + " is not a finite number > 0");
  }
  static const char* const POSE_NAMES[6] = { "x", "y", "z", "roll", "pitch", "yaw" };
  for (int i = 0; i < 6; ++i)
  {
    if (!std::isfinite(placement.pose[i]))
    {
      throw detail::modelLoadError(path, std::string("model_pose ") + POSE_NAMES[i] + " = " +
                                             detail::number(placement.pose[i]) + " is not finite");
    }
  }
}

void checkCoordinates(const std::string& path, const TriangleMesh& mesh, const std::vector<InfinitePlane>& planes)
{
  for (const InfinitePlane& plane : planes)
  {
    const bool finite = plane.point.allFinite() && plane.normal.allFinite();
    if (!finite || plane.point.cwiseAbs().maxCoeff() > MAX_ABS_COORDINATE_M)
      throw detail::modelLoadError(path, "the plane of " + plane.source + " passes through (" +
                                             detail::number(plane.point.x()) + ", " + detail::number(plane.point.y()) +
                                             ", " + detail::number(plane.point.z()) +
                                             ") m after placement: not finite or beyond +-1e9 m");
  }
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
  {
    for (int v = 0; v < 3; ++v)
    {
      const Eigen::Vector3d& p = mesh.triangles[t][v];
      const bool finite = p.allFinite();
      if (!finite || p.cwiseAbs().maxCoeff() > MAX_ABS_COORDINATE_M)
      {
        throw detail::modelLoadError(
            path, "triangle " + std::to_string(t) + " has the vertex (" + detail::number(p.x()) + ", " +
                      detail::number(p.y()) + ", " + detail::number(p.z()) +
                      ") m after placement: " + (finite ? "a coordinate beyond +-1e9 m" : "a non-finite coordinate"));
      }
    }
  }
}

LoadedModel loadModelUnguarded(const std::string& path, const ModelPlacement& placement,
                               const ModelLoadOptions& options)
{
  using Clock = std::chrono::steady_clock;
  const Clock::time_point start = Clock::now();
  checkPlacement(path, placement);
  const std::string head = checkFileAndReadHead(path);
  detail::recordFileRead(path);

  LoadedModel model;
  model.path = path;
  model.name = modelNameFromPath(path);
  if (isSdfFile(path))
  {
    detail::loadSdf(path, options, model);
  }
  else if (isUrdfFile(path))
  {
    detail::loadUrdf(path, options, model);
    model.stages.push_back({ "parse", secondsSince(start), model.format });
  }
  else
  {
    model.mesh = isVrml(path, head) ? detail::loadVrml(path, model.format) : detail::loadWithAssimp(path, model.format);
    model.stages.push_back({ "parse", secondsSince(start), model.format });
  }
  const Clock::time_point placed = Clock::now();
  if (model.mesh.empty() && model.planes.empty())
  {
    throw detail::modelLoadError(path, "it contains no geometry (no triangles; points and lines are ignored)");
  }

  const bool identity = placement.scale == 1.0 &&
                        std::all_of(placement.pose, placement.pose + 6, [](double value) { return value == 0.0; });
  if (!identity)
  {
    const Eigen::Affine3d pose = poseFromXYZRPY(placement.pose[0], placement.pose[1], placement.pose[2],
                                                placement.pose[3], placement.pose[4], placement.pose[5]);
    const Eigen::Affine3d transform = pose * Eigen::Scaling(placement.scale);
    model.mesh.transform(transform);
    for (InfinitePlane& plane : model.planes)
    {
      plane.point = transform * plane.point;
      plane.normal = (pose.linear() * plane.normal).normalized();
    }
  }
  checkCoordinates(path, model.mesh, model.planes);
  model.degenerate_triangles = model.mesh.degenerateCount();
  // Placing and checking the triangles belongs to the triangles stage.
  const double placing = secondsSince(placed);
  auto triangles = std::find_if(model.stages.begin(), model.stages.end(),
                                [](const LoadStage& stage) { return stage.name == "triangles"; });
  if (triangles == model.stages.end())
    model.stages.push_back({ "triangles", placing, std::to_string(model.mesh.size()) + " triangles" });
  else
    triangles->seconds += placing;
  model.load_seconds = secondsSince(start);
  return model;
}

}  // namespace

LoadedModel loadModel(const std::string& path, const ModelPlacement& placement, const ModelLoadOptions& options)
{
  // The loader's boundary: whatever a parser library throws leaves as a ModelLoadError naming the file.
  try
  {
    return loadModelUnguarded(path, placement, options);
  }
  catch (const MapBuilderError&)
  {
    throw;
  }
  catch (const std::bad_alloc&)
  {
    throw detail::modelLoadError(path, detail::outOfMemory());
  }
  catch (const std::exception& e)
  {
    throw detail::modelLoadError(path, std::string("unexpected error: ") + e.what());
  }
  catch (...)
  {
    throw detail::modelLoadError(path, "unexpected error (an exception that is not a std::exception)");
  }
}

std::string resolveModelFileName(const std::string& name)
{
  std::error_code error;
  if (name.empty() || name[0] == '/' || std::filesystem::exists(name, error))
    return name;
  std::string searched;
  const std::string found = detail::GazeboPaths("").findResource(name, searched);
  return found.empty() ? name : found;
}

bool isSdfFile(const std::string& path)
{
  const std::string name = toLower(path);
  return endsWith(name, ".world") || endsWith(name, ".sdf");
}

bool isUrdfFile(const std::string& path)
{
  const std::string name = toLower(path);
  return endsWith(name, ".urdf") || endsWith(name, ".xacro");
}

std::string toString(GeometrySource source)
{
  return source == GeometrySource::VISUAL ? "visual" : "collision";
}

GeometrySource parseGeometrySource(const std::string& text)
{
  if (text == "collision")
    return GeometrySource::COLLISION;
  if (text == "visual")
    return GeometrySource::VISUAL;
  throw ParameterError("invalid parameter geometry_source = \"" + text + "\": must be \"collision\" or \"visual\"");
}

std::string modelNameFromPath(const std::string& path)
{
  std::string file = std::filesystem::path(path).filename().string();
  if (endsWith(toLower(file), ".gz"))
  {
    file.resize(file.size() - 3);
  }
  if (endsWith(toLower(file), ".urdf.xacro"))
  {
    file.resize(file.size() - 6);  // "cell.urdf.xacro" -> "cell"
  }
  return std::filesystem::path(file).stem().string();
}

}  // namespace map_builder::core