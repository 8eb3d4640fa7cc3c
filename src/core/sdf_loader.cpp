// SDF back end of loadModel(): sdformat parses a Gazebo world (or a file with one model) and
// resolves every pose through its frame graph; this file turns each model's collision (or visual)
// geometry into map-frame triangles.
//
// Decisions, also in the README:
// - Every model is mapped, static or not (a world's furniture is often non-static); the robot and
//   other moving things are left out with exclude_models. Actors and lights are never mapped.
//   A world left with no geometry at all is an error, since its map would be empty.
// - Poses: world -> model -> nested model -> link -> collision, each resolved by sdformat's
//   SemanticPose (so relative_to, <frame> and placement frames count). A world's first <state>
//   then moves models and links to the world poses it records, as Gazebo does when it loads one.
// - <plane> collisions are infinite (as in Gazebo's physics): kept as planes, clipped per grid by
//   meshForGrid(). A <plane> visual is the finite size x size rectangle Gazebo draws.
// - Round shapes are tessellated as sdf_loader.h says; <polyline> as Gazebo extrudes it (z = 0 to
//   the first polyline's height, nested polylines are holes); meshes go through loadModel()'s
//   assimp/VRML path, with <scale> and <submesh> (name matched against assimp's mesh and node
//   names; <center> moves the submesh's bounding-box centre to the origin before scaling).
// - <heightmap> and the deprecated <image> are refused as unsupported, naming the model; an
//   element that is no SDF geometry at all is refused as unknown.

#include "sdf_loader.h"

#include "loaders_internal.h"
#include "map_builder/core/errors.h"

#include <assimp/Importer.hpp>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <console_bridge/console.h>
#include <fnmatch.h>
#include <sdf/sdf.hh>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

namespace map_builder::core
{
namespace detail
{
namespace
{
namespace fs = std::filesystem;

/// Messages of one sdformat call, shown when the file is refused.
constexpr std::size_t MAX_REPORTED_ERRORS = 3;

// sdformat's console and console_bridge (which its URDF fallback logs through) are process-wide,
// so every SDF load runs under this lock.
std::mutex& sdformatMutex()
{
  static std::mutex mutex;
  return mutex;
}

/**
 * For the duration of one load: sdformat's console goes into a string (its XML error details are
 * only printed, and the core prints nothing), and console_bridge messages from this thread (the
 * URDF parser sdformat tries on a broken SDF) are dropped; messages of other threads still reach
 * the previous handler. Both are restored afterwards.
 */
class ParserOutputCapture : public console_bridge::OutputHandler
{
public:
  ParserOutputCapture()
    : console_(sdf::Console::Instance())
    , previous_stream_(console_->GetMsgStream().GetStream())
    , previous_handler_(console_bridge::getOutputHandler())
    , thread_(std::this_thread::get_id())
  {
    console_->GetMsgStream().SetStream(&text_);
    console_bridge::useOutputHandler(this);
  }
  ~ParserOutputCapture() override
  {
    console_bridge::useOutputHandler(previous_handler_);
    console_->GetMsgStream().SetStream(previous_stream_);
  }
  ParserOutputCapture(const ParserOutputCapture&) = delete;
  ParserOutputCapture& operator=(const ParserOutputCapture&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char* filename, int line) override
  {
    if (std::this_thread::get_id() != thread_ && previous_handler_ != nullptr)
      previous_handler_->log(text, level, filename, line);
  }

  /// The captured "Error" lines without colour codes and source locations, joined by "; ".
  std::string errors() const
  {
    std::string plain;
    const std::string raw = text_.str();
    for (std::size_t i = 0; i < raw.size(); ++i)
    {
      if (raw[i] == '\033')
      {
        while (i < raw.size() && raw[i] != 'm')
          ++i;
        continue;
      }
      plain += raw[i];
    }
    std::string joined;
    std::istringstream lines(plain);
    for (std::string line; std::getline(lines, line);)
    {
      if (line.compare(0, 5, "Error") != 0)
        continue;
      const std::size_t bracket = line.find("] ");
      line = bracket == std::string::npos ? line.substr(5) : line.substr(bracket + 2);
      while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back())))
        line.pop_back();
      if (!line.empty())
        joined += (joined.empty() ? "" : "; ") + line;
    }
    return joined;
  }

private:
  sdf::ConsolePtr console_;
  std::ostream* previous_stream_;
  console_bridge::OutputHandler* previous_handler_;
  std::thread::id thread_;
  std::ostringstream text_;
};

std::string lower(std::string text)
{
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
  return text;
}

std::string quoted(const std::string& text) { return "'" + text + "'"; }

std::string number(double value)
{
  std::ostringstream out;
  out.precision(9);
  out << value;
  return out.str();
}

std::vector<std::string> splitPathList(const char* variable)
{
  std::vector<std::string> dirs;
  const char* value = std::getenv(variable);
  if (value == nullptr)
    return dirs;
  std::istringstream in(value);
  for (std::string dir; std::getline(in, dir, ':');)
    if (!dir.empty())
      dirs.push_back(dir);
  return dirs;
}

bool pathExists(const fs::path& path)
{
  std::error_code error;
  return fs::exists(path, error);
}

/// The `<name>` of a package.xml, or "" (a package whose manifest cannot be read keeps its folder name).
std::string packageName(const fs::path& manifest)
{
  std::ifstream in(manifest);
  std::ostringstream text;
  text << in.rdbuf();
  const std::string xml = text.str();
  const std::size_t open = xml.find("<name>");
  const std::size_t close = open == std::string::npos ? open : xml.find("</name>", open);
  if (close == std::string::npos)
    return "";
  std::string name = xml.substr(open + 6, close - open - 6);
  name.erase(0, name.find_first_not_of(" \t\r\n"));
  name.erase(name.find_last_not_of(" \t\r\n") + 1);
  return name;
}

/// Depth-first search below `dir` for the package `name`, not descending into packages (as rospack).
std::string crawlForPackage(const fs::path& dir, const std::string& name, int depth)
{
  std::error_code error;
  if (pathExists(dir / "package.xml"))
  {
    const std::string declared = packageName(dir / "package.xml");
    return (declared.empty() ? dir.filename().string() : declared) == name ? dir.string() : "";
  }
  if (depth == 0 || pathExists(dir / "CATKIN_IGNORE") || pathExists(dir / "rospack_nosubdirs"))
    return "";
  for (fs::directory_iterator it(dir, error), end; !error && it != end; it.increment(error))
  {
    const std::string child = it->path().filename().string();
    if (child.empty() || child[0] == '.' || !it->is_directory(error))
      continue;
    const std::string found = crawlForPackage(it->path(), name, depth - 1);
    if (!found.empty())
      return found;
  }
  return "";
}

/// The folder of ROS package `name` on ROS_PACKAGE_PATH, or "".
std::string findRosPackage(const std::string& name)
{
  // Crawling a system share folder is slow, so the usual layouts are tried first.
  const std::vector<std::string> roots = splitPathList("ROS_PACKAGE_PATH");
  for (const std::string& root : roots)
  {
    const fs::path candidate = fs::path(root) / name;
    if (pathExists(candidate / "package.xml"))
      return candidate.string();
    if (fs::path(root).filename() == name && pathExists(fs::path(root) / "package.xml"))
      return root;
  }
  constexpr int MAX_CRAWL_DEPTH = 5;
  for (const std::string& root : roots)
  {
    const std::string found = crawlForPackage(root, name, MAX_CRAWL_DEPTH);
    if (!found.empty())
      return found;
  }
  return "";
}

/// Splits "NAME/rest" into its first path element and the rest.
std::pair<std::string, std::string> splitFirst(const std::string& path)
{
  const std::size_t slash = path.find('/');
  return slash == std::string::npos ? std::make_pair(path, std::string()) :
                                      std::make_pair(path.substr(0, slash), path.substr(slash + 1));
}

Eigen::Affine3d toEigen(const ignition::math::Pose3d& pose)
{
  Eigen::Affine3d transform = Eigen::Affine3d::Identity();
  // Quaternion to matrix keeps a yaw-only rotation's z row and column exactly (0, 0, 1), so
  // horizontal planes stay exactly horizontal.
  const ignition::math::Quaterniond& q = pose.Rot();
  transform.linear() = Eigen::Quaterniond(q.W(), q.X(), q.Y(), q.Z()).normalized().toRotationMatrix();
  transform.translation() = Eigen::Vector3d(pose.Pos().X(), pose.Pos().Y(), pose.Pos().Z());
  return transform;
}

Eigen::Vector3d toEigen(const ignition::math::Vector3d& v) { return Eigen::Vector3d(v.X(), v.Y(), v.Z()); }

std::string describeErrors(const sdf::Errors& errors)
{
  std::string text;
  for (std::size_t i = 0; i < errors.size() && i < MAX_REPORTED_ERRORS; ++i)
  {
    std::string entry = errors[i].Message();
    if (errors[i].LineNumber())
      entry = "line " + std::to_string(*errors[i].LineNumber()) + ": " + entry;
    if (errors[i].FilePath() && !errors[i].FilePath()->empty())
      entry = fs::path(*errors[i].FilePath()).filename().string() + " " + entry;
    text += (text.empty() ? "" : "; ") + entry;
  }
  if (errors.size() > MAX_REPORTED_ERRORS)
    text += "; and " + std::to_string(errors.size() - MAX_REPORTED_ERRORS) + " more";
  return text;
}

/// World poses recorded by a world's first <state> (Gazebo applies them on load).
struct StatePoses
{
  bool has_pose = false;
  Eigen::Affine3d pose = Eigen::Affine3d::Identity();
  std::map<std::string, Eigen::Affine3d> links;
  std::map<std::string, StatePoses> models;
  Eigen::Vector3d scale = Eigen::Vector3d::Ones();  // scales the shapes of the model's own links
};

void readStateModels(const sdf::ElementPtr& parent, std::map<std::string, StatePoses>& models)
{
  for (sdf::ElementPtr child = parent->GetFirstElement(); child; child = child->GetNextElement())
  {
    if (child->GetName() != "model" || !child->GetAttribute("name"))
      continue;
    StatePoses& state = models[child->GetAttribute("name")->GetAsString()];
    for (sdf::ElementPtr e = child->GetFirstElement(); e; e = e->GetNextElement())
    {
      if (e->GetName() == "pose")
      {
        state.has_pose = true;
        state.pose = toEigen(e->Get<ignition::math::Pose3d>());
      }
      else if (e->GetName() == "scale")
        state.scale = toEigen(e->Get<ignition::math::Vector3d>());
      else if (e->GetName() == "link" && e->GetAttribute("name") && e->HasElement("pose"))
        state.links[e->GetAttribute("name")->GetAsString()] =
            toEigen(e->FindElement("pose")->Get<ignition::math::Pose3d>());
    }
    readStateModels(child, state.models);
  }
}

/// Everything one SDF load shares.
class SdfReader
{
public:
  SdfReader(const std::string& path, const ModelLoadOptions& options, LoadedModel& model)
    : path_(path)
    , world_dir_(fs::absolute(fs::path(path)).parent_path().string())
    , options_(options)
    , model_(model)
    , pattern_used_(options.exclude_models.size(), false)
  {
  }

  void read()
  {
    sdf::ParserConfig config;
    config.SetFindCallback([this](const std::string& uri) {
      std::string searched;
      return resolveSdfUri(uri, world_dir_, world_dir_, searched);
    });
    sdf::Root root;
    std::string console;
    sdf::Errors errors;
    {
      ParserOutputCapture capture;
      errors = root.Load(path_, config);
      console = capture.errors();
    }
    if (!errors.empty())
    {
      // sdformat reports broken XML only as "Unable to read file"; tinyxml2's reason and line are
      // in what it printed: "Error parsing XML in file [<path>]: Error=<code> ... Line number=<n>...".
      const std::size_t xml = console.find("Error parsing XML");
      const std::size_t detail = xml == std::string::npos ? xml : console.find("]: ", xml);
      if (detail != std::string::npos)
      {
        std::string reason = console.substr(detail + 3);
        reason = reason.substr(0, reason.find("; "));
        if (reason.compare(0, 6, "Error=") == 0)
          reason.erase(0, 6);
        throw modelLoadError(path_, "it is not well-formed XML: " + reason);
      }
      // A value sdformat cannot parse is explained only in what it printed ("Unable to set value ...").
      const std::size_t value = console.find("Unable to set value");
      std::string printed = value == std::string::npos ? "" : console.substr(value);
      printed = printed.substr(0, printed.find("; "));
      const std::string reasons = describeErrors(errors);
      const std::string hint = reasons.find("Unable to find uri[model://") == std::string::npos ?
                                   "" :
                                   " (model:// folders are searched in GAZEBO_MODEL_PATH, SDF_PATH, the world's "
                                   "folder, ~/.gazebo/models and /usr/share/gazebo*/models)";
      throw modelLoadError(path_, "the SDF is not valid: " + reasons + (printed.empty() ? "" : " (" + printed + ")") +
                                      hint);
    }
    const std::string original = root.Element() ? root.Element()->OriginalVersion() : "";
    model_.format = "SDF " + (original.empty() ? root.Version() : original) + " (sdformat " SDF_VERSION_FULL "), " +
                    toString(options_.geometry_source) + " geometry";

    std::size_t models = 0;
    if (root.WorldCount() > 0)
    {
      if (root.WorldCount() > 1)
        model_.warnings.push_back(path_ + ": " + std::to_string(root.WorldCount()) +
                                  " worlds; only the first, '" + root.WorldByIndex(0)->Name() + "', is mapped");
      const sdf::World& world = *root.WorldByIndex(0);
      const sdf::ElementPtr state = world.Element() ? world.Element()->FindElement("state") : nullptr;
      if (state)
        readStateModels(state, state_.models);
      for (uint64_t m = 0; m < world.ModelCount(); ++m)
        addModel(*world.ModelByIndex(m), Eigen::Affine3d::Identity(), "", state_.models, models);
    }
    else if (root.Model() != nullptr)
    {
      // A model file: its own <pose> places it in the world, as when Gazebo spawns it.
      const Eigen::Affine3d pose = toEigen(root.Model()->RawPose());
      addModel(*root.Model(), pose, "", state_.models, models, true);
    }
    else
    {
      throw modelLoadError(path_, "it contains no <world> and no <model> (nothing to map)");
    }

    for (std::size_t p = 0; p < options_.exclude_models.size(); ++p)
      if (!pattern_used_[p])
        model_.warnings.push_back(path_ + ": exclude_models pattern '" + options_.exclude_models[p] +
                                  "' matches no model");
    if (model_.mesh.empty() && model_.planes.empty())
    {
      std::string reason = "the world has no geometry to map: " + std::to_string(models) + " model(s) with no " +
                           toString(options_.geometry_source) + " geometry";
      if (!model_.excluded_models.empty())
      {
        reason += ", " + std::to_string(model_.excluded_models.size()) + " excluded by exclude_models (";
        for (std::size_t i = 0; i < model_.excluded_models.size(); ++i)
          reason += (i ? ", " : "") + model_.excluded_models[i];
        reason += ")";
      }
      throw modelLoadError(path_, reason);
    }
  }

private:
  bool excluded(const std::string& name, const std::string& scoped)
  {
    bool any = false;
    for (std::size_t p = 0; p < options_.exclude_models.size(); ++p)
    {
      const char* pattern = options_.exclude_models[p].c_str();
      if (fnmatch(pattern, name.c_str(), 0) == 0 || fnmatch(pattern, scoped.c_str(), 0) == 0)
        pattern_used_[p] = any = true;
    }
    return any;
  }

  [[noreturn]] void fail(const std::string& where, const std::string& reason) const
  {
    throw modelLoadError(path_, where + ": " + reason);
  }

  Eigen::Affine3d resolve(const sdf::SemanticPose& pose, const std::string& where) const
  {
    ignition::math::Pose3d resolved;
    const sdf::Errors errors = pose.Resolve(resolved);
    if (!errors.empty())
      fail(where, "its pose cannot be resolved: " + describeErrors(errors));
    return toEigen(resolved);
  }

  /**
   * Adds `model` and its nested models. `parent` is the world pose of the frame sdformat resolves
   * the model's pose in (the world, or the parent model); `is_root` when the pose is already in it.
   */
  void addModel(const sdf::Model& model, const Eigen::Affine3d& parent, const std::string& scope,
                const std::map<std::string, StatePoses>& states, std::size_t& count, bool is_root = false)
  {
    const std::string scoped = scope.empty() ? model.Name() : scope + "::" + model.Name();
    if (excluded(model.Name(), scoped))
    {
      model_.excluded_models.push_back(scoped);
      return;
    }
    ++count;
    const std::string where = "model " + quoted(scoped);
    const auto state_it = states.find(model.Name());
    const StatePoses* state = state_it == states.end() ? nullptr : &state_it->second;
    const Eigen::Vector3d shape_scale = state != nullptr ? state->scale : Eigen::Vector3d::Ones();
    if (!shape_scale.allFinite() || (shape_scale.array() <= 0.0).any())
      fail(where, "its <state> scale (" + number(shape_scale.x()) + ", " + number(shape_scale.y()) + ", " +
                      number(shape_scale.z()) + ") must be finite and > 0");

    const Eigen::Affine3d model_pose = state != nullptr && state->has_pose ?
                                           state->pose :
                                           (is_root ? parent : parent * resolve(model.SemanticPose(), where));
    for (uint64_t l = 0; l < model.LinkCount(); ++l)
    {
      const sdf::Link& link = *model.LinkByIndex(l);
      const std::string link_where = where + " link " + quoted(link.Name());
      const auto link_state = state == nullptr ? nullptr : &state->links;
      const bool moved = link_state != nullptr && link_state->count(link.Name()) > 0;
      const Eigen::Affine3d link_pose =
          moved ? link_state->at(link.Name()) : model_pose * resolve(link.SemanticPose(), link_where);
      if (options_.geometry_source == GeometrySource::COLLISION)
      {
        for (uint64_t c = 0; c < link.CollisionCount(); ++c)
        {
          const sdf::Collision& collision = *link.CollisionByIndex(c);
          const std::string geometry_where = link_where + " collision " + quoted(collision.Name());
          addGeometry(collision.Geom(), link_pose * resolve(collision.SemanticPose(), geometry_where), shape_scale,
                      true, collision.Element(), geometry_where);
        }
      }
      else
      {
        for (uint64_t v = 0; v < link.VisualCount(); ++v)
        {
          const sdf::Visual& visual = *link.VisualByIndex(v);
          const std::string geometry_where = link_where + " visual " + quoted(visual.Name());
          addGeometry(visual.Geom(), link_pose * resolve(visual.SemanticPose(), geometry_where), shape_scale,
                      false, visual.Element(), geometry_where);
        }
      }
    }
    static const std::map<std::string, StatePoses> NO_STATES;
    for (uint64_t n = 0; n < model.ModelCount(); ++n)
      addModel(*model.ModelByIndex(n), model_pose, scoped, state == nullptr ? NO_STATES : state->models, count);
  }

  void addTriangles(TriangleMesh shape, const Eigen::Affine3d& pose)
  {
    shape.transform(pose);
    model_.mesh.append(shape);
  }

  void checkSize(const std::string& what, double value, const std::string& where) const
  {
    if (!std::isfinite(value) || value < 0.0)
      fail(where, what + " " + number(value) + " is not a finite number >= 0");
  }

  /**
   * Adds one geometry at `pose`. `scale` is a <state> scale, applied to the shape's dimensions in
   * its own frame as Gazebo scales shapes: box sizes and ellipsoid radii per axis, a cylinder's or
   * capsule's radius by max(sx, sy) and length by sz, a sphere's radius by the largest factor, a
   * mesh's and a polyline's coordinates per axis.
   */
  void addGeometry(const sdf::Geometry* geometry, const Eigen::Affine3d& pose, const Eigen::Vector3d& scale,
                   bool collision, const sdf::ElementPtr& element, const std::string& where)
  {
    if (geometry == nullptr)
      return;
    const double radial = std::max(scale.x(), scale.y());
    switch (geometry->Type())
    {
      case sdf::GeometryType::BOX:
      {
        const Eigen::Vector3d size = toEigen(geometry->BoxShape()->Size());
        for (int a = 0; a < 3; ++a)
          checkSize("box size", size[a], where);
        addTriangles(boxTriangles(size.cwiseProduct(scale)), pose);
        return;
      }
      case sdf::GeometryType::CYLINDER:
      {
        const sdf::Cylinder& cylinder = *geometry->CylinderShape();
        checkSize("cylinder radius", cylinder.Radius(), where);
        checkSize("cylinder length", cylinder.Length(), where);
        addTriangles(cylinderTriangles(cylinder.Radius() * radial, cylinder.Length() * scale.z()), pose);
        return;
      }
      case sdf::GeometryType::SPHERE:
      {
        const double r = geometry->SphereShape()->Radius() * scale.maxCoeff();
        checkSize("sphere radius", geometry->SphereShape()->Radius(), where);
        addTriangles(ellipsoidTriangles(Eigen::Vector3d(r, r, r)), pose);
        return;
      }
      case sdf::GeometryType::CAPSULE:
      {
        const sdf::Capsule& capsule = *geometry->CapsuleShape();
        checkSize("capsule radius", capsule.Radius(), where);
        checkSize("capsule length", capsule.Length(), where);
        addTriangles(capsuleTriangles(capsule.Radius() * radial, capsule.Length() * scale.z()), pose);
        return;
      }
      case sdf::GeometryType::ELLIPSOID:
      {
        const Eigen::Vector3d radii = toEigen(geometry->EllipsoidShape()->Radii());
        for (int a = 0; a < 3; ++a)
          checkSize("ellipsoid radius", radii[a], where);
        addTriangles(ellipsoidTriangles(radii.cwiseProduct(scale)), pose);
        return;
      }
      case sdf::GeometryType::PLANE:
        addPlane(*geometry->PlaneShape(), pose, scale, collision, where);
        return;
      case sdf::GeometryType::MESH:
        addMesh(*geometry->MeshShape(), pose * Eigen::Scaling(scale), where);
        return;
      case sdf::GeometryType::HEIGHTMAP:
        fail(where, "<heightmap> geometry is not supported; add the model to exclude_models to map the rest");
      case sdf::GeometryType::EMPTY:
      default:
        break;
    }
    // sdformat 12 has no DOM class for <polyline>, and keeps elements it does not know.
    const sdf::ElementPtr shape = geometry->Element() ? geometry->Element()->GetFirstElement() : nullptr;
    if (!shape || shape->GetName() == "empty")
      return;
    if (shape->GetName() == "polyline")
      return addPolylines(geometry->Element(), pose * Eigen::Scaling(scale), where);
    if (shape->GetName() == "image")
      fail(where, "<image> geometry is not supported; add the model to exclude_models to map the rest");
    fail(where, "unknown geometry <" + shape->GetName() + "> in SDF " + (element ? element->OriginalVersion() : "") +
                    " (SDF geometries: box, cylinder, sphere, plane, polyline, mesh, heightmap, empty; capsule and "
                    "ellipsoid from SDF 1.8)");
  }

  void addPlane(const sdf::Plane& plane, const Eigen::Affine3d& pose, const Eigen::Vector3d& scale, bool collision,
                const std::string& where)
  {
    const Eigen::Vector3d normal = toEigen(plane.Normal());
    if (!normal.allFinite() || normal.isZero(0.0))
      fail(where, "plane normal (" + number(normal.x()) + ", " + number(normal.y()) + ", " + number(normal.z()) +
                      ") is not a finite non-zero vector");
    const Eigen::Vector3d unit = normal.normalized();
    if (collision)
    {
      InfinitePlane infinite;
      infinite.point = pose.translation();
      infinite.normal = (pose.linear() * unit).normalized();
      infinite.source = where;
      model_.planes.push_back(infinite);
      return;
    }
    // Visual: the rectangle Gazebo draws, its x and y axes turned onto the plane by the shortest rotation.
    const double sx = plane.Size().X() * scale.x() / 2.0, sy = plane.Size().Y() * scale.y() / 2.0;
    Eigen::Affine3d onto = Eigen::Affine3d::Identity();
    onto.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), unit).toRotationMatrix();
    TriangleMesh rectangle;
    const Eigen::Vector3d a(-sx, -sy, 0), b(sx, -sy, 0), c(sx, sy, 0), d(-sx, sy, 0);
    rectangle.triangles.push_back({ a, b, c });
    rectangle.triangles.push_back({ a, c, d });
    addTriangles(rectangle, pose * onto);
  }

  void addPolylines(const sdf::ElementPtr& geometry, const Eigen::Affine3d& pose, const std::string& where)
  {
    std::vector<std::vector<Eigen::Vector2d>> polygons;
    double height = 0.0;
    for (sdf::ElementPtr polyline = geometry->GetFirstElement(); polyline; polyline = polyline->GetNextElement())
    {
      if (polyline->GetName() != "polyline")
        continue;
      std::vector<Eigen::Vector2d> points;
      for (sdf::ElementPtr e = polyline->GetFirstElement(); e; e = e->GetNextElement())
      {
        if (e->GetName() == "point")
        {
          const ignition::math::Vector2d p = e->Get<ignition::math::Vector2d>();
          points.emplace_back(p.X(), p.Y());
        }
        else if (e->GetName() == "height" && polygons.empty())
        {
          height = e->Get<double>();  // Gazebo extrudes every polyline to the first one's height
        }
      }
      if (points.size() > 1 && points.front() == points.back())
        points.pop_back();
      if (points.size() < 3)
        fail(where, "a <polyline> needs at least 3 distinct points, it has " + std::to_string(points.size()));
      for (const Eigen::Vector2d& p : points)
        if (!p.allFinite())
          fail(where, "a <polyline> point is not finite");
      polygons.push_back(points);
    }
    checkSize("polyline height", height, where);
    addTriangles(polylineTriangles(polygons, height), pose);
  }

  void addMesh(const sdf::Mesh& mesh, const Eigen::Affine3d& pose, const std::string& where)
  {
    const std::string uri = mesh.Uri();
    const std::string file_dir =
        mesh.FilePath().empty() ? world_dir_ : fs::absolute(fs::path(mesh.FilePath())).parent_path().string();
    std::string searched;
    const std::string file = resolveSdfUri(uri, file_dir, world_dir_, searched);
    if (file.empty())
      fail(where, "mesh uri '" + uri + "' cannot be resolved (" + searched + ")");
    if (isSdfFile(file))
      fail(where, "mesh uri '" + uri + "' names an SDF file, not a mesh");
    const Eigen::Vector3d scale = toEigen(mesh.Scale());
    if (!scale.allFinite() || (scale.array() <= 0.0).any())
      fail(where, "mesh scale (" + number(scale.x()) + ", " + number(scale.y()) + ", " + number(scale.z()) +
                      ") must be finite and > 0");

    const std::string key = file + "\n" + mesh.Submesh() + "\n" + (mesh.CenterSubmesh() ? "1" : "0");
    auto cached = meshes_.find(key);
    if (cached == meshes_.end())
    {
      TriangleMesh triangles;
      try
      {
        triangles = mesh.Submesh().empty() ? loadModel(file).mesh :
                                             loadSubmesh(file, mesh.Submesh(), mesh.CenterSubmesh());
      }
      catch (const ModelLoadError& e)
      {
        fail(where, "mesh uri '" + uri + "': " + e.what());
      }
      cached = meshes_.emplace(key, std::move(triangles)).first;
    }
    addTriangles(cached->second, pose * Eigen::Scaling(scale));
  }

  /// The triangles of the meshes named `name` (or attached to nodes named `name`), Z up as loadModel() gives them.
  TriangleMesh loadSubmesh(const std::string& file, const std::string& name, bool center) const
  {
    // The whole file goes through loadModel() first, so it meets the same checks (and gives the
    // same errors) as any mesh before assimp reads it again here for its parts' names.
    loadModel(file);
    Assimp::Importer importer;
    const aiScene* scene = importer.ReadFile(file, aiProcess_Triangulate | aiProcess_ValidateDataStructure);
    if (scene == nullptr || scene->mRootNode == nullptr)
      throw modelLoadError(file, std::string("assimp cannot read it: ") + importer.GetErrorString());
    const std::string ext = lower(fs::path(file).extension().string());
    Eigen::Affine3d up = Eigen::Affine3d::Identity();
    if (ext == ".dae" || ext == ".zae" || ext == ".gltf" || ext == ".glb")
    {
      Eigen::Matrix3d y_up_to_z_up;
      y_up_to_z_up << 1, 0, 0, 0, 0, -1, 0, 1, 0;
      up.linear() = y_up_to_z_up;
    }
    TriangleMesh triangles;
    std::set<std::string> names;
    collectSubmesh(*scene, *scene->mRootNode, up, name, false, triangles, names);
    if (triangles.empty())
    {
      std::string available;
      for (const std::string& n : names)
        available += (available.empty() ? "" : ", ") + quoted(n);
      throw modelLoadError(file, "it has no submesh " + quoted(name) + " with triangles (names: " +
                                     (available.empty() ? "none" : available) + ")");
    }
    if (center)
    {
      const Eigen::Vector3d middle = triangles.bounds().center();
      Eigen::Affine3d shift = Eigen::Affine3d::Identity();
      shift.translation() = -middle;
      triangles.transform(shift);
    }
    return triangles;
  }

  static void collectSubmesh(const aiScene& scene, const aiNode& node, const Eigen::Affine3d& parent,
                             const std::string& name, bool node_selected, TriangleMesh& out,
                             std::set<std::string>& names)
  {
    const aiMatrix4x4& m = node.mTransformation;
    Eigen::Matrix4d matrix;
    matrix << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4;
    const Eigen::Affine3d world = parent * Eigen::Affine3d(matrix);
    const bool selected = node_selected || name == node.mName.C_Str();
    if (node.mName.length > 0)
      names.insert(node.mName.C_Str());
    for (unsigned int n = 0; n < node.mNumMeshes; ++n)
    {
      const aiMesh& part = *scene.mMeshes[node.mMeshes[n]];
      if (part.mName.length > 0)
        names.insert(part.mName.C_Str());
      if (!selected && name != part.mName.C_Str())
        continue;
      detail::appendAssimpMesh(part, world, out);
    }
    for (unsigned int c = 0; c < node.mNumChildren; ++c)
      collectSubmesh(scene, *node.mChildren[c], world, name, selected, out, names);
  }

  const std::string path_;
  const std::string world_dir_;
  const ModelLoadOptions& options_;
  LoadedModel& model_;
  std::vector<bool> pattern_used_;
  StatePoses state_;
  std::map<std::string, TriangleMesh> meshes_;
};

}  // namespace

std::string resolveSdfUri(const std::string& uri, const std::string& file_dir, const std::string& world_dir,
                          std::string& searched)
{
  auto first = [](const std::vector<fs::path>& candidates, std::string& tried) -> std::string {
    for (const fs::path& candidate : candidates)
    {
      if (pathExists(candidate))
        return candidate.lexically_normal().string();
      tried += (tried.empty() ? "" : ", ") + candidate.string();
    }
    return "";
  };
  auto below = [](const std::vector<std::string>& dirs, const std::string& rest) {
    std::vector<fs::path> candidates;
    for (const std::string& dir : dirs)
      candidates.push_back(fs::path(dir) / rest);
    return candidates;
  };
  auto modelDirs = [&world_dir]() {
    std::vector<std::string> dirs = splitPathList("GAZEBO_MODEL_PATH");
    for (const std::string& dir : splitPathList("SDF_PATH"))
      dirs.push_back(dir);
    dirs.push_back(world_dir);
    if (const char* home = std::getenv("HOME"))
      dirs.push_back(std::string(home) + "/.gazebo/models");
    // Where Gazebo installs its own models (ground_plane, sun, ...), which its setup.sh adds.
    std::error_code error;
    for (fs::directory_iterator it("/usr/share", error), end; !error && it != end; it.increment(error))
    {
      const std::string name = it->path().filename().string();
      if (name.compare(0, 6, "gazebo") == 0 && pathExists(it->path() / "models"))
        dirs.push_back((it->path() / "models").string());
    }
    return dirs;
  };

  searched.clear();
  std::string tried;
  const std::size_t colon = uri.find("://");
  const std::string scheme = colon == std::string::npos ? "" : lower(uri.substr(0, colon));
  const std::string rest = colon == std::string::npos ? uri : uri.substr(colon + 3);
  std::string found;
  if (scheme == "model" || scheme == "package")
  {
    // The ROS package is looked up only when needed: a crawl of ROS_PACKAGE_PATH can be slow.
    // Plain variables, not a structured binding: the lambdas below capture them (C++17).
    const auto name_and_inner = splitFirst(rest);
    const std::string name = name_and_inner.first, inner = name_and_inner.second;
    std::string package_dir;
    bool package_searched = false;
    auto inPackage = [&]() {
      if (!package_searched)
        package_dir = findRosPackage(name);
      package_searched = true;
      return package_dir.empty() ? std::string() : first({ fs::path(package_dir) / inner }, tried);
    };
    if (scheme == "package")
      found = inPackage();
    if (found.empty())
      found = first(below(modelDirs(), rest), tried);
    if (found.empty() && scheme == "model")
      found = inPackage();
    if (found.empty())
      searched = "looked in " + tried +
                 (package_dir.empty() ? "; no ROS package '" + name + "' on ROS_PACKAGE_PATH" : "");
    return found;
  }
  if (!scheme.empty() && scheme != "file")
  {
    searched = "the '" + scheme + "://' scheme is not supported: nothing is downloaded";
    return "";
  }
  if (fs::path(rest).is_absolute())
    found = first({ fs::path(rest) }, tried);
  else
    found = first({ fs::path(file_dir) / rest, fs::path(world_dir) / rest }, tried);
  if (found.empty())
    searched = "looked for " + tried;
  return found;
}

void loadSdf(const std::string& path, const ModelLoadOptions& options, LoadedModel& model)
{
  std::lock_guard<std::mutex> lock(sdformatMutex());
  SdfReader(path, options, model).read();
}

}  // namespace detail
}  // namespace map_builder::core
