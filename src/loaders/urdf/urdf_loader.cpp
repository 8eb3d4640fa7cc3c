// URDF back end of loadModel(): urdfdom (the parser sdformat and ROS use) reads the robot tree,
// and the links are placed here, at every joint's zero position.
//
// Decisions, also in doc/urdf.md:
// - Links are placed as robot_state_publisher places them without joint states: the chain of
//   joint origins from the root, whatever the joint type. Where Gazebo and rviz/MoveIt agree
//   (every link with an <inertial>), this is what sdformat's URDF converter gives after lumping
//   fixed joints (a test checks it against that converter). Where they differ, the map follows
//   rviz and MoveIt: sdformat leaves out a link without <inertial> (or with zero mass) and the
//   links below it unless a fixed joint lumps it into a parent — a whole workcell written for
//   MoveIt would vanish — and it rewrites package:// as model://, so the converter is not used.
// - Shapes and their tessellation are the SDF loader's: URDF's cylinder, like SDF's, is centred
//   on its origin along z. A mesh filename is resolved as an SDF mesh URI (package:// through
//   ROS_PACKAGE_PATH first; relative names against the URDF's folder) and loaded like map_model,
//   then scaled by its `scale` (negative factors mirror, as rviz draws them). A mesh that cannot
//   be found or read is a tolerated fault (rviz, MoveIt and Gazebo show the robot without it):
//   a load warning, or the load error under strict_world.

#include "loaders/urdf/internal/urdf_loader.h"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include "loaders/gazebo/internal/sdf_loader.h"
#include "loaders/gazebo/internal/sdf_parsing.h"
#include "loaders/gazebo/internal/xml_text.h"
#include "loaders/internal/load_inputs.h"
#include "loaders/internal/loaders_internal.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/subprocess.h"
#include "map_builder/util/text.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
namespace fs = std::filesystem;

/// Text without terminal colour codes and surrounding white space.
std::string plainText(const std::string& text)
{
  std::string plain;
  for (std::size_t i = 0; i < text.size(); ++i)
  {
    if (text[i] == '\033')
    {
      while (i < text.size() && !std::isalpha(static_cast<unsigned char>(text[i])))
        ++i;
      continue;
    }
    plain += text[i];
  }
  const std::size_t begin = plain.find_first_not_of(" \t\r\n");
  const std::size_t end = plain.find_last_not_of(" \t\r\n");
  return begin == std::string::npos ? "" : plain.substr(begin, end - begin + 1);
}

/**
 * For the duration of one urdfdom parse, the warnings and errors it logs through console_bridge
 * from this thread are collected (the core prints nothing); other threads' messages still reach
 * the previous handler. Taken under sdformatMutex(), which every capture of console_bridge holds.
 */
class ConsoleBridgeCapture : public console_bridge::OutputHandler
{
public:
  ConsoleBridgeCapture() : previous_(console_bridge::getOutputHandler()), thread_(std::this_thread::get_id())
  {
    console_bridge::useOutputHandler(this);
  }
  ~ConsoleBridgeCapture() override { console_bridge::useOutputHandler(previous_); }
  ConsoleBridgeCapture(const ConsoleBridgeCapture&) = delete;
  ConsoleBridgeCapture& operator=(const ConsoleBridgeCapture&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char* filename, int line) override
  {
    if (std::this_thread::get_id() != thread_)
    {
      if (previous_ != nullptr)
        previous_->log(text, level, filename, line);
      return;
    }
    // urdfdom quotes values whole ("Unable to parse component [...]"); one may be 1 MiB long.
    const std::string message = clippedMessage(plainText(text));
    std::string& sink = level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR ? errors_ : warnings_;
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN && !message.empty())
      sink += (sink.empty() ? "" : "; ") + message;
  }

  const std::string& errors() const { return errors_; }
  const std::string& warnings() const { return warnings_; }

private:
  console_bridge::OutputHandler* previous_;
  std::thread::id thread_;
  std::string errors_, warnings_;
};

Eigen::Affine3d toEigen(const urdf::Pose& pose)
{
  Eigen::Affine3d transform = Eigen::Affine3d::Identity();
  // As the SDF loader: quaternion to matrix keeps a yaw-only rotation's z row and column exact.
  const urdf::Rotation& q = pose.rotation;
  transform.linear() = Eigen::Quaterniond(q.w, q.x, q.y, q.z).normalized().toRotationMatrix();
  transform.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return transform;
}

/// The last `count` non-empty lines of `text`, joined by " | ".
std::string lastLines(const std::string& text, std::size_t count)
{
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
  {
    line = plainText(line);
    if (!line.empty())
      lines.push_back(line);
  }
  std::string joined;
  for (std::size_t i = lines.size() > count ? lines.size() - count : 0; i < lines.size(); ++i)
    joined += (joined.empty() ? "" : " | ") + lines[i];
  return joined;
}

class UrdfReader
{
public:
  UrdfReader(const std::string& path, const ModelLoadOptions& options, LoadedModel& model)
    : path_(path)
    , dir_(fs::absolute(fs::path(path)).parent_path().string())
    , options_(options)
    , model_(model)
    , exclude_(options.exclude_models)
  {
  }

  void read()
  {
    const bool xacro = endsWith(toLower(path_), ".xacro");
    std::uintmax_t file_bytes = 0;
    const std::string text = xacro ? expandXacro(path_) : readFile(file_bytes);
    if (xacro)
      file_bytes = text.size();
    const std::string bound_fault = urdfBoundFault(text, file_bytes);
    if (!bound_fault.empty())
      throw modelLoadError(path_, (xacro ? "the URDF that xacro wrote: " : "") + bound_fault);
    urdf::ModelInterfaceSharedPtr robot;
    std::string errors, warnings;
    {
      std::lock_guard<std::mutex> lock(sdformatMutex());
      ConsoleBridgeCapture capture;
      robot = urdf::parseURDF(text);
      errors = capture.errors();
      warnings = capture.warnings();
    }
    // urdfdom drops some malformed elements with an error and still returns a model: that would
    // change the geometry, so any error refuses the file.
    if (!robot || !robot->getRoot() || !errors.empty())
      throw modelLoadError(path_,
                           std::string(xacro ? "the URDF that xacro wrote" : "it") +
                               " is not a URDF urdfdom can read: " + (errors.empty() ? "no reason given" : errors));
    if (!warnings.empty())
      model_.warnings.push_back(path_ + ": urdfdom: " + warnings);
    model_.format = std::string(xacro ? "URDF from xacro" : "URDF") + " (urdfdom), " +
                    toString(options_.geometry_source) + " geometry";

    const std::string& name = robot->getName();
    std::size_t links = 0;
    if (exclude_.matches(name, name))
      model_.excluded_models.push_back(name);
    else
      addLinks(*robot->getRoot(), name, links);

    exclude_.warnUnused(path_, "matches neither the robot '" + name + "' nor any of its links", model_);
    if (model_.mesh.empty())
    {
      std::string reason = "the URDF has no geometry to map: " + std::to_string(links) + " link(s) with no " +
                           toString(options_.geometry_source) + " geometry";
      if (!model_.excluded_models.empty())
      {
        reason += ", excluded by exclude_models: ";
        for (std::size_t i = 0; i < model_.excluded_models.size(); ++i)
          reason += (i ? ", " : "") + model_.excluded_models[i];
      }
      if (left_out_ > 0)
        reason += ", " + std::to_string(left_out_) + " mesh element(s) left out: " + model_.warnings.back();
      else if (options_.geometry_source == GeometrySource::COLLISION && model_.excluded_models.empty())
        reason += " (geometry_source: visual maps its <visual> elements)";
      throw modelLoadError(path_, reason);
    }
  }

private:
  /// The file's first MAX_XML_FILE_BYTES (and one more); `file_bytes` receives its size.
  std::string readFile(std::uintmax_t& file_bytes) const
  {
    std::string text;
    if (!readXmlFile(path_, text, file_bytes))
      throw modelLoadError(path_, "the file cannot be read");
    return text;
  }

  /// Every link from the root down, each placed by the chain of joint origins above it. Without
  /// recursion: a chain of 20 000 links (each its parent's only child) is as deep as the tree goes.
  void addLinks(const urdf::Link& root, const std::string& robot, std::size_t& links)
  {
    std::vector<std::pair<const urdf::Link*, Eigen::Affine3d>> pending = { { &root, Eigen::Affine3d::Identity() } };
    while (!pending.empty())
    {
      const auto [link, pose] = pending.back();
      pending.pop_back();
      if (!addLink(*link, pose, robot, links))
        continue;
      // Pushed in reverse, so that children come off in file order (the order the triangles had).
      for (auto child = link->child_links.rbegin(); child != link->child_links.rend(); ++child)
        pending.emplace_back(child->get(), pose * toEigen((*child)->parent_joint->parent_to_joint_origin_transform));
    }
  }

  /// One link's geometry at `pose`; false when exclude_models leaves it (and the links below it) out.
  bool addLink(const urdf::Link& link, const Eigen::Affine3d& pose, const std::string& robot, std::size_t& links)
  {
    const std::string scoped = robot + "::" + link.name;
    if (exclude_.matches(link.name, scoped))
    {
      model_.excluded_models.push_back(scoped);
      return false;
    }
    ++links;
    const std::string where = "link " + quoted(link.name);
    if (options_.geometry_source == GeometrySource::COLLISION)
    {
      for (std::size_t c = 0; c < link.collision_array.size(); ++c)
      {
        const urdf::Collision& collision = *link.collision_array[c];
        addGeometry(
            collision.geometry, pose * toEigen(collision.origin),
            where + " collision " + (collision.name.empty() ? "#" + std::to_string(c + 1) : quoted(collision.name)));
      }
    }
    else
    {
      for (std::size_t v = 0; v < link.visual_array.size(); ++v)
      {
        const urdf::Visual& visual = *link.visual_array[v];
        addGeometry(visual.geometry, pose * toEigen(visual.origin),
                    where + " visual " + (visual.name.empty() ? "#" + std::to_string(v + 1) : quoted(visual.name)));
      }
    }
    return true;
  }

  void checkSize(const std::string& what, double value, const std::string& where) const
  {
    if (!std::isfinite(value) || value < 0.0)
      failAt(path_, where, what + " " + number(value) + " is not a finite number >= 0");
  }

  void addTriangles(TriangleMesh shape, const Eigen::Affine3d& pose)
  {
    shape.transform(pose);
    model_.mesh.append(shape);
  }

  void addGeometry(const urdf::GeometrySharedPtr& geometry, const Eigen::Affine3d& pose, const std::string& where)
  {
    if (!geometry)
      return;
    switch (geometry->type)
    {
      case urdf::Geometry::BOX:
      {
        const urdf::Vector3& dim = static_cast<const urdf::Box&>(*geometry).dim;
        const Eigen::Vector3d size(dim.x, dim.y, dim.z);
        for (int a = 0; a < 3; ++a)
          checkSize("box size", size[a], where);
        return addTriangles(boxTriangles(size), pose);
      }
      case urdf::Geometry::CYLINDER:
      {
        const urdf::Cylinder& cylinder = static_cast<const urdf::Cylinder&>(*geometry);
        checkSize("cylinder radius", cylinder.radius, where);
        checkSize("cylinder length", cylinder.length, where);
        return addTriangles(cylinderTriangles(cylinder.radius, cylinder.length), pose);
      }
      case urdf::Geometry::SPHERE:
      {
        const double r = static_cast<const urdf::Sphere&>(*geometry).radius;
        checkSize("sphere radius", r, where);
        return addTriangles(ellipsoidTriangles(Eigen::Vector3d(r, r, r)), pose);
      }
      case urdf::Geometry::MESH:
        return addMesh(static_cast<const urdf::Mesh&>(*geometry), pose, where);
    }
  }

  void addMesh(const urdf::Mesh& mesh, const Eigen::Affine3d& pose, const std::string& where)
  {
    const Eigen::Vector3d scale(mesh.scale.x, mesh.scale.y, mesh.scale.z);
    if (!scale.allFinite() || (scale.array() == 0.0).any())
      failAt(path_, where,
             "mesh scale (" + number(scale.x()) + ", " + number(scale.y()) + ", " + number(scale.z()) +
                 ") must be finite and non-zero");
    auto cached = meshes_.find(mesh.filename);
    if (cached == meshes_.end())
    {
      // A mesh that cannot be found or read is what rviz, MoveIt and Gazebo leave out of the
      // robot with an error while showing the rest: a tolerated fault, as in an SDF world.
      std::string searched, unreadable;
      TriangleMesh triangles;
      const std::string file = resolveSdfUri(mesh.filename, dir_, dir_, searched);
      if (file.empty())
        unreadable = "cannot be resolved (" + searched + ")";
      else if (isSdfFile(file) || isUrdfFile(file))
        failAt(path_, where, "mesh " + quoted(mesh.filename) + " names a world or robot description, not a mesh");
      else
      {
        try
        {
          triangles = loadModel(file).mesh;
        }
        catch (const ModelLoadError& e)
        {
          unreadable = std::string("cannot be read: ") + e.what();
        }
      }
      cached = meshes_.emplace(mesh.filename, CachedMesh{ std::move(triangles), unreadable }).first;
    }
    if (!cached->second.unreadable.empty())
    {
      ++left_out_;
      return tolerateFault(path_,
                           where + ": mesh " + quoted(mesh.filename) + " " + cached->second.unreadable +
                               "; the element is left out of the map, as rviz, MoveIt and Gazebo show the "
                               "robot without it",
                           options_, model_);
    }
    addTriangles(cached->second.triangles, pose * Eigen::Scaling(scale));
  }

  const std::string path_;
  const std::string dir_;
  const ModelLoadOptions& options_;
  LoadedModel& model_;
  ExcludePatterns exclude_;
  struct CachedMesh
  {
    TriangleMesh triangles;
    std::string unreadable;  ///< why the file could not be used; empty when it loaded
  };
  std::map<std::string, CachedMesh> meshes_;
  std::size_t left_out_ = 0;  ///< mesh elements left out as tolerated faults
};

}  // namespace

std::string expandXacro(const std::string& path)
{
  // xacro reads what its includes, $(find), $(env), $(arg) and Python expressions name: a list
  // map_builder cannot know, so its output is never taken from the load cache.
  recordUncacheable("xacro reads files and settings map_builder cannot list");
  std::string search_path;
  const std::string xacro = findOnPath("xacro", search_path);
  const std::string file = fs::absolute(fs::path(path)).lexically_normal().string();
  if (xacro.empty())
  {
    std::string urdf = fs::path(file).filename().string();
    urdf = urdf.substr(0, urdf.size() - std::string(".xacro").size());
    if (!endsWith(toLower(urdf), ".urdf"))
      urdf += ".urdf";
    throw modelLoadError(path, "it is a xacro file and the xacro command is not on PATH (" +
                                   (search_path.empty() ? std::string("PATH is empty") : "PATH=" + search_path) +
                                   "); install xacro (a ROS distribution's xacro package puts it on PATH; Debian 12 "
                                   "packages none; pip's xacro expands files without $(find ...)) or expand the file "
                                   "first: xacro " +
                                   file + " > " + urdf);
  }

  SubprocessOptions run;
  // Includes relative to the file then resolve the same whichever rule the xacro version follows.
  run.working_directory = fs::path(file).parent_path().string();
  run.timeout_s = XACRO_TIMEOUT_SECONDS;
  SubprocessResult expanded;
  try
  {
    expanded = runSubprocess(xacro, { xacro, file }, run);
  }
  catch (const SubprocessError& e)
  {
    throw modelLoadError(path, e.what());
  }
  if (expanded.timed_out)
    throw modelLoadError(path, "xacro did not finish within " + std::to_string(XACRO_TIMEOUT_SECONDS) + " s");
  if (!expanded.succeeded())
  {
    const std::string said = lastLines(expanded.err, 3);
    throw modelLoadError(path, xacro + " failed (" + expanded.describeEnd() + ")" + (said.empty() ? "" : ": " + said));
  }
  const std::string& output = expanded.out;
  if (plainText(output).empty())
    throw modelLoadError(path, xacro + " wrote no URDF");
  return output;
}

std::string urdfBoundFault(const std::string& text, std::uintmax_t file_bytes, std::size_t max_links)
{
  const XmlScan scan = scanXml(text);
  const std::string fault = xmlBoundFault(scan, file_bytes);
  if (!fault.empty())
    return fault;
  // The link tree as urdfdom builds it: every <joint> of the <robot> makes its <child link> a child of its <parent
  // link>.
  const auto nameOf = [&text](const XmlElementSpan& element, const char* attribute)
  {
    const auto attributes = xmlAttributes(text, element);
    if (!attributes)
      return std::string();
    const auto found = attributes->find(attribute);
    return found == attributes->end() ? std::string() : found->second;
  };
  const auto inRobot = [&scan](const XmlElementSpan& element)
  {
    return element.parent >= 0 && scan.elements[std::size_t(element.parent)].name == "robot" &&
           scan.elements[std::size_t(element.parent)].parent < 0;
  };
  std::size_t links = 0;
  std::map<std::string, std::string> parent_of;
  std::map<int, std::pair<std::string, std::string>> joints;  // <joint> element -> (parent, child)
  for (std::size_t e = 0; e < scan.elements.size(); ++e)
  {
    const XmlElementSpan& element = scan.elements[e];
    if (inRobot(element))
      links += element.name == "link";
    const int joint = element.parent;
    if ((element.name == "parent" || element.name == "child") && joint >= 0 &&
        scan.elements[std::size_t(joint)].name == "joint" && inRobot(scan.elements[std::size_t(joint)]))
      (element.name == "parent" ? joints[joint].first : joints[joint].second) = nameOf(element, "link");
  }
  for (const auto& [joint, ends] : joints)
    if (!ends.first.empty() && !ends.second.empty())
      parent_of.emplace(ends.second, ends.first);
  // Each link's level (a root is 1), walking up to a link of known level or a root without
  // recursion; a loop of joints (urdfdom's own error) ends the walk.
  std::map<std::string, std::size_t> level;
  std::size_t deepest = 0;
  std::string deepest_link;
  for (const auto& entry : parent_of)
  {
    std::vector<std::string> path;  // links of unknown level, upwards
    std::set<std::string> on_path;
    std::size_t base = 0;
    for (std::string at = entry.first;;)
    {
      const auto known = level.find(at);
      if (known != level.end())
      {
        base = known->second;
        break;
      }
      if (!on_path.insert(at).second)
        break;
      path.push_back(at);
      const auto up = parent_of.find(at);
      if (up == parent_of.end())
        break;
      at = up->second;
    }
    for (auto it = path.rbegin(); it != path.rend(); ++it)
    {
      level[*it] = ++base;
      if (base > deepest)
      {
        deepest = base;
        deepest_link = *it;
      }
    }
  }
  std::string root = deepest_link;
  for (std::size_t steps = 0; steps < deepest && parent_of.count(root); ++steps)
    root = parent_of.at(root);
  if (deepest > MAX_URDF_TREE_DEPTH)
    return "its link tree is " + std::to_string(deepest) + " levels deep (from link " + detail::quoted(root) + " to " +
           detail::quoted(deepest_link) + "), more than the " + std::to_string(MAX_URDF_TREE_DEPTH) +
           " levels that map_builder lets urdfdom read (urdfdom frees the links recursively, one call per level)";
  if (links > max_links)
    return "it has " + std::to_string(links) + " links, more than the " + std::to_string(max_links) +
           " of a URDF that map_builder lets sdformat convert (about 1.7 MB and 20 ms each); map_builder's own URDF "
           "loader reads larger ones: load the file on its own (map_model, or one of map_models with its pose)";
  return "";
}

void loadUrdf(const std::string& path, const ModelLoadOptions& options, LoadedModel& model)
{
  atLoaderBoundary(path, "urdfdom (or map_builder's URDF loader)", [&] { UrdfReader(path, options, model).read(); });
}

}  // namespace detail
}  // namespace map_builder::core
