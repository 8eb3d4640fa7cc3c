// SDF back end of loadModel(): sdformat parses a Gazebo world (or a file with one model) and
// resolves every pose through its frame graph; this file turns each model's collision (or visual)
// geometry into map-frame triangles. Running sdformat is sdf_parsing.cpp, URI lookup gazebo_paths.cpp,
// shape tessellation sdf_shapes.cpp, mesh files assimp_loader.cpp.
//
// Decisions, also in doc/gazebo_worlds.md:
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
//   assimp/VRML path, with <scale> and <submesh> (named as Gazebo's ColladaLoader names COLLADA
//   submeshes, see MeshParts; <center> moves the submesh's bounding-box centre to the origin before scaling).
// - <heightmap> terrains are built and placed as Gazebo 11 simulates them (heightmap.h); the
//   deprecated <image> is refused as unsupported, naming the model; an element that is no SDF
//   geometry at all is refused as unknown.

#include "loaders/gazebo/internal/sdf_loader.h"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sdf/sdf.hh>
#include <sstream>

#include "loaders/gazebo/internal/gazebo_paths.h"
#include "loaders/gazebo/internal/heightmap.h"
#include "loaders/gazebo/internal/sdf_diagnostics.h"
#include "loaders/gazebo/internal/sdf_includes.h"
#include "loaders/gazebo/internal/sdf_parsing.h"
#include "loaders/gazebo/internal/sdf_tolerance.h"
#include "loaders/internal/loaders_internal.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/timing.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
namespace fs = std::filesystem;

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

Eigen::Vector3d toEigen(const ignition::math::Vector3d& v)
{
  return Eigen::Vector3d(v.X(), v.Y(), v.Z());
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

/**
 * The DOM objects of `parent`'s `tag` children, in file order. sdformat keeps only the first of
 * several children of one name (DUPLICATE_NAME); Gazebo 11 loads every one, so the others are
 * loaded here on their own into `standalone` (they have no frame graph: their poses are taken
 * relative to their parent).
 */
template <typename T, typename ByName, typename Load>
std::vector<std::pair<const T*, bool>> everyChild(const sdf::ElementPtr& parent, const std::string& tag,
                                                  const ByName& by_name, const Load& load, std::deque<T>& standalone)
{
  std::vector<std::pair<const T*, bool>> children;  // the object, and whether sdformat's graph holds it
  if (!parent)
    return children;
  for (sdf::ElementPtr element = parent->GetFirstElement(); element; element = element->GetNextElement())
  {
    if (element->GetName() != tag)
      continue;
    const std::string name = element->GetAttribute("name") ? element->GetAttribute("name")->GetAsString() : "";
    const T* dom = by_name(name);
    if (dom != nullptr && dom->Element() == element)
    {
      children.emplace_back(dom, true);
      continue;
    }
    standalone.emplace_back();
    load(standalone.back(), element);
    children.emplace_back(&standalone.back(), false);
  }
  return children;
}

using Clock = std::chrono::steady_clock;

/// Everything one SDF load shares.
class SdfReader
{
public:
  SdfReader(const std::string& path, const ModelLoadOptions& options, LoadedModel& model)
    : path_(path)
    , world_dir_(fs::absolute(fs::path(path)).parent_path().string())
    , options_(options)
    , model_(model)
    , exclude_(options.exclude_models)
    , paths_(world_dir_)
    , model_files_(options.keep_parsed_model_files)
  {
  }

  void read()
  {
    const Clock::time_point start = Clock::now();
    if (options_.read_includes_in_world)
      parseSdfFile(path_, paths_, parsed_);
    else
      parseSdfFile(path_, paths_, parsed_,
                   [this](const SdfSourceFiles& sources)
                   { return detachIncludes(sources, paths_, model_files_, detached_); });
    for (const ParsedSdf::Fault& fault : parsed_.faults)
      tolerateSdfFault(fault.fault, path_, fault.what, options_, model_);
    reviewSdfErrors(parsed_, path_, options_, model_);
    const double parse_seconds = secondsSince(start);
    const sdf::Root& root = parsed_.root;
    const std::string original = root.Element() ? root.Element()->OriginalVersion() : "";
    model_.format = "SDF " + (original.empty() ? root.Version() : original) + " (sdformat " SDF_VERSION_FULL "), " +
                    toString(options_.geometry_source) + " geometry";

    const Clock::time_point walk = Clock::now();
    std::size_t models = 0;
    if (root.WorldCount() > 0)
    {
      if (root.WorldCount() > 1)
        model_.warnings.push_back(path_ + ": " + std::to_string(root.WorldCount()) + " worlds; only the first, '" +
                                  root.WorldByIndex(0)->Name() + "', is mapped");
      const sdf::World& world = *root.WorldByIndex(0);
      const sdf::ElementPtr state = world.Element() ? world.Element()->FindElement("state") : nullptr;
      if (state)
        readStateModels(state, state_.models);
      addModelsOf(
          world.Element(), [&world](const std::string& name) { return world.ModelByName(name); }, true,
          Eigen::Affine3d::Identity(), "", state_.models, models);
    }
    else if (root.Model() != nullptr)
    {
      // A model file: its own <pose> places it in the world, as when Gazebo spawns it.
      const Eigen::Affine3d pose = toEigen(root.Model()->RawPose());
      addModel(*root.Model(), true, pose, "", state_.models, models, true);
    }
    else
    {
      throw modelLoadError(path_, "it contains no <world> and no <model> (nothing to map)");
    }

    exclude_.warnUnused(path_, "matches no model", model_);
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
      // What was left out is what the user needs to see (e.g. a mesh of a model the collection lacks).
      if (!model_.warnings.empty())
      {
        std::string first = model_.warnings.front();
        if (first.compare(0, path_.size() + 2, path_ + ": ") == 0)
          first.erase(0, path_.size() + 2);
        reason += "; " + std::to_string(model_.warnings.size()) + " load warning(s), the first: " + first;
      }
      throw modelLoadError(path_, reason);
    }
    const double walk_seconds = secondsSince(walk);
    std::string parse_detail = "sdformat " SDF_VERSION_FULL ", " + std::to_string(parsed_.files) + " SDF file" +
                               (parsed_.files == 1 ? "" : "s");
    if (!detached_.includes.empty())
      parse_detail += ", " + std::to_string(detached_.includes.size()) + " of " +
                      std::to_string(detached_.world_includes) + " includes placed by map_builder";
    model_.stages.push_back({ "parse", parse_seconds, parse_detail });
    model_.stages.push_back(
        { "meshes", mesh_seconds_, std::to_string(mesh_files_) + " mesh file" + (mesh_files_ == 1 ? "" : "s") });
    model_.stages.push_back({ "triangles", std::max(0.0, walk_seconds - mesh_seconds_),
                              std::to_string(model_.mesh.size()) + " triangles, " + std::to_string(models) + " model" +
                                  (models == 1 ? "" : "s") });
  }

private:
  template <typename ByName>
  std::vector<std::pair<const sdf::Model*, bool>> models_of(const sdf::ElementPtr& parent, const ByName& by_name)
  {
    return everyChild<sdf::Model>(
        parent, "model", by_name,
        [](sdf::Model& model, const sdf::ElementPtr& element) { model.Load(element, sdf::ParserConfig()); },
        standalone_models_);
  }

  /// The folder of the SDF file an element comes from (`file_path`, maybe a repaired copy), for relative URIs.
  std::string sourceDir(const std::string& file_path) const
  {
    return file_path.empty() ? world_dir_ : fs::absolute(fs::path(parsed_.original(file_path))).parent_path().string();
  }

  /**
   * The pose of an object in its parent's frame as sdformat's frame graph resolves it (so
   * relative_to and <frame>s count). Where the graph cannot resolve it — a graph fault
   * sdformat reported, or an object it dropped as a duplicate (`in_graph` false) — its <pose> is
   * taken relative to its parent, as Gazebo 11 places objects of SDF before 1.7.
   */
  Eigen::Affine3d resolve(const sdf::SemanticPose& pose, const ignition::math::Pose3d& raw, bool in_graph,
                          const std::string& where)
  {
    ignition::math::Pose3d resolved;
    const sdf::Errors errors = pose.Resolve(resolved);
    if (errors.empty())
      return toEigen(resolved);
    if (in_graph)
      tolerateSdfFault(SdfFault::FRAME_GRAPH, path_,
                       where + ": its pose cannot be resolved through the frame graph (" + describeErrors(errors) +
                           "); placed by its <pose> relative to its parent",
                       options_, model_);
    return toEigen(raw);
  }

  /**
   * Adds `model` and its nested models. `parent` is the world pose of the frame sdformat resolves
   * the model's pose in (the world, or the parent model); `is_root` when the pose is already in it.
   */
  void addModel(const sdf::Model& model, bool in_graph, const Eigen::Affine3d& parent, const std::string& scope,
                const std::map<std::string, StatePoses>& states, std::size_t& count, bool is_root = false,
                const std::string& name_in_world = "", const std::optional<Eigen::Affine3d>& pose_in_parent = {})
  {
    const std::string& name = name_in_world.empty() ? model.Name() : name_in_world;
    const std::string scoped = scope.empty() ? name : scope + "::" + name;
    if (exclude_.matches(name, scoped))
    {
      model_.excluded_models.push_back(scoped);
      return;
    }
    ++count;
    const std::string where = "model " + quoted(scoped);
    const auto state_it = states.find(name);
    const StatePoses* state = state_it == states.end() ? nullptr : &state_it->second;
    const Eigen::Vector3d shape_scale = state != nullptr ? state->scale : Eigen::Vector3d::Ones();
    checkStateScale(state, where);

    const Eigen::Affine3d model_pose =
        state != nullptr && state->has_pose
            ? state->pose
            : (is_root ? parent
                       : parent * (pose_in_parent ? *pose_in_parent
                                                  : resolve(model.SemanticPose(), model.RawPose(), in_graph, where)));
    const auto links = everyChild<sdf::Link>(
        model.Element(), "link", [&model](const std::string& name) { return model.LinkByName(name); },
        [](sdf::Link& link, const sdf::ElementPtr& element) { link.Load(element); }, standalone_links_);
    for (const auto& [link_ptr, link_in_graph] : links)
    {
      const sdf::Link& link = *link_ptr;
      const bool graph = in_graph && link_in_graph;
      const std::string link_where = where + " link " + quoted(link.Name());
      const auto link_state = state == nullptr ? nullptr : &state->links;
      const bool moved = link_state != nullptr && link_state->count(link.Name()) > 0;
      const Eigen::Affine3d link_pose =
          moved ? link_state->at(link.Name())
                : model_pose * resolve(link.SemanticPose(), link.RawPose(), graph, link_where);
      if (options_.geometry_source == GeometrySource::COLLISION)
      {
        const auto collisions = everyChild<sdf::Collision>(
            link.Element(), "collision", [&link](const std::string& name) { return link.CollisionByName(name); },
            [](sdf::Collision& collision, const sdf::ElementPtr& element) { collision.Load(element); },
            standalone_collisions_);
        for (const auto& [collision, collision_in_graph] : collisions)
        {
          const std::string geometry_where = link_where + " collision " + quoted(collision->Name());
          addGeometry(collision->Geom(),
                      link_pose * resolve(collision->SemanticPose(), collision->RawPose(), graph && collision_in_graph,
                                          geometry_where),
                      shape_scale, true, collision->Element(), geometry_where);
        }
      }
      else
      {
        const auto visuals = everyChild<sdf::Visual>(
            link.Element(), "visual", [&link](const std::string& name) { return link.VisualByName(name); },
            [](sdf::Visual& visual, const sdf::ElementPtr& element) { visual.Load(element); }, standalone_visuals_);
        for (const auto& [visual, visual_in_graph] : visuals)
        {
          const std::string geometry_where = link_where + " visual " + quoted(visual->Name());
          addGeometry(
              visual->Geom(),
              link_pose * resolve(visual->SemanticPose(), visual->RawPose(), graph && visual_in_graph, geometry_where),
              shape_scale, false, visual->Element(), geometry_where);
        }
      }
    }
    static const std::map<std::string, StatePoses> NO_STATES;
    addModelsOf(
        model.Element(), [&model](const std::string& name) { return model.ModelByName(name); }, in_graph, model_pose,
        scoped, state == nullptr ? NO_STATES : state->models, count);
  }

  /**
   * Adds the models of `parent` (the world or a model, `scope` its scoped name) in file order:
   * those sdformat read, and those of the <include>s placed here (sdf_includes.h), each as
   * sdformat places an included model: the include's pose, else the file's, relative to the parent.
   */
  template <typename ByName>
  void addModelsOf(const sdf::ElementPtr& parent, const ByName& by_name, bool in_graph, const Eigen::Affine3d& pose,
                   const std::string& scope, const std::map<std::string, StatePoses>& states, std::size_t& count)
  {
    const auto read = models_of(parent, by_name);
    std::vector<int> order(read.size(), -1);
    const auto group = detached_.groups.find(scope);
    if (group != detached_.groups.end())
    {
      if (group->second.sdformat_models == read.size())
      {
        order = group->second.order;
      }
      else
      {
        // sdformat left out a model it reported: its models first, then the placed ones.
        for (int entry : group->second.order)
          if (entry >= 0)
            order.push_back(entry);
      }
    }
    std::size_t next = 0;
    for (int entry : order)
    {
      if (entry < 0)
      {
        addModel(*read[next].first, in_graph && read[next].second, pose, scope, states, count);
        ++next;
        continue;
      }
      const DetachedInclude& include = detached_.includes[std::size_t(entry)];
      const sdf::Model& model = *include.parsed->root.Model();
      const Eigen::Affine3d own_pose = toEigen(include.pose ? *include.pose : model.RawPose());
      if (!include.wrapper)
      {
        addModel(model, in_graph, pose, scope, states, count, false, include.name, own_pose);
        continue;
      }
      // The model around it, which has no links and no other model: what addModel() does for such a model.
      const std::string& name = include.wrapper->name;
      const std::string scoped = scope.empty() ? name : scope + "::" + name;
      if (exclude_.matches(name, scoped))
      {
        model_.excluded_models.push_back(scoped);
        continue;
      }
      ++count;
      const auto state_it = states.find(name);
      const StatePoses* state = state_it == states.end() ? nullptr : &state_it->second;
      checkStateScale(state, "model " + quoted(scoped));
      const Eigen::Affine3d wrapper_pose =
          state != nullptr && state->has_pose ? state->pose : pose * toEigen(include.wrapper->pose);
      static const std::map<std::string, StatePoses> NO_STATES;
      addModel(model, in_graph, wrapper_pose, scoped, state == nullptr ? NO_STATES : state->models, count, false,
               include.name, own_pose);
    }
  }

  /// A <state> scale must be finite and > 0 (the whole world is refused otherwise).
  void checkStateScale(const StatePoses* state, const std::string& where) const
  {
    const Eigen::Vector3d shape_scale = state != nullptr ? state->scale : Eigen::Vector3d::Ones();
    if (!shape_scale.allFinite() || (shape_scale.array() <= 0.0).any())
      failAt(path_, where,
             "its <state> scale (" + number(shape_scale.x()) + ", " + number(shape_scale.y()) + ", " +
                 number(shape_scale.z()) + ") must be finite and > 0");
  }

  void addTriangles(TriangleMesh shape, const Eigen::Affine3d& pose)
  {
    shape.transform(pose);
    model_.mesh.append(shape);
  }

  void checkSize(const std::string& what, double value, const std::string& where) const
  {
    if (!std::isfinite(value) || value < 0.0)
      failAt(path_, where, what + " " + number(value) + " is not a finite number >= 0");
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
        addHeightmap(*geometry->HeightmapShape(), pose, collision, where);
        return;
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
      failAt(path_, where, "<image> geometry is not supported; add the model to exclude_models to map the rest");
    failAt(path_, where,
           "unknown geometry <" + shape->GetName() + "> in SDF " + (element ? element->OriginalVersion() : "") +
               " (SDF geometries: box, cylinder, sphere, plane, polyline, mesh, heightmap, empty; capsule and "
               "ellipsoid from SDF 1.8)");
  }

  /// A <heightmap>: the closed terrain solid placed as Gazebo 11 places it (heightmap.h); <state> scale does not apply.
  void addHeightmap(const sdf::Heightmap& heightmap, const Eigen::Affine3d& pose, bool collision,
                    const std::string& where)
  {
    const std::string uri = heightmap.Uri();
    const std::string file_dir = sourceDir(heightmap.FilePath());
    std::string searched;
    HeightmapParams params;
    params.file = paths_.resolve(uri, file_dir, searched);
    if (params.file.empty())
      failAt(path_, where, "heightmap uri " + quoted(uri) + " cannot be resolved (" + searched + ")");
    // Optional elements are in the DOM only when the file has them; sdformat 12 reports SDF 1.9's
    // <sampling> default (1) otherwise, Gazebo 11 (SDF 1.7) samples 2.
    const sdf::ElementPtr element = heightmap.Element();
    params.size = toEigen(heightmap.Size());
    params.size_given = element && element->HasElement("size");
    params.pos = toEigen(heightmap.Position());
    if (element && element->HasElement("sampling"))
    {
      const unsigned int sampling = heightmap.Sampling();
      if (sampling == 0 || (sampling & (sampling - 1)) != 0)
        model_.warnings.push_back(path_ + ": " + where + ": heightmap sampling " + std::to_string(sampling) +
                                  " is not a power of 2; 2 is used, as Gazebo does");
      else
        params.sampling = sampling;
    }
    std::vector<std::string> notes;
    TriangleMesh terrain;
    try
    {
      terrain = placedHeightmap(params, pose, collision, notes);
    }
    catch (const HeightmapError& e)
    {
      failAt(path_, where, "heightmap uri " + quoted(uri) + ": " + e.what());
    }
    for (const std::string& note : notes)
      model_.warnings.push_back(path_ + ": " + where + ": heightmap: " + note);
    model_.mesh.append(terrain);
  }

  void addPlane(const sdf::Plane& plane, const Eigen::Affine3d& pose, const Eigen::Vector3d& scale, bool collision,
                const std::string& where)
  {
    const Eigen::Vector3d normal = toEigen(plane.Normal());
    if (!normal.allFinite() || normal.isZero(0.0))
      failAt(path_, where,
             "plane normal (" + number(normal.x()) + ", " + number(normal.y()) + ", " + number(normal.z()) +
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
        failAt(path_, where, "a <polyline> needs at least 3 distinct points, it has " + std::to_string(points.size()));
      for (const Eigen::Vector2d& p : points)
        if (!p.allFinite())
          failAt(path_, where, "a <polyline> point is not finite");
      polygons.push_back(points);
    }
    checkSize("polyline height", height, where);
    addTriangles(polylineTriangles(polygons, height), pose);
  }

  void addMesh(const sdf::Mesh& mesh, const Eigen::Affine3d& pose, const std::string& where)
  {
    const std::string uri = mesh.Uri();
    const std::string file_dir = sourceDir(mesh.FilePath());
    std::string searched;
    const std::string file = paths_.resolve(uri, file_dir, searched);
    if (file.empty())
      return tolerateSdfFault(SdfFault::MESH_MISSING, path_,
                              where + ": mesh uri " + quoted(uri) + " cannot be resolved (" + searched + ")", options_,
                              model_);
    if (isSdfFile(file))
      failAt(path_, where, "mesh uri " + quoted(uri) + " names an SDF file, not a mesh");
    const Eigen::Vector3d scale = toEigen(mesh.Scale());
    if (!scale.allFinite() || (scale.array() <= 0.0).any())
      failAt(path_, where,
             "mesh scale (" + number(scale.x()) + ", " + number(scale.y()) + ", " + number(scale.z()) +
                 ") must be finite and > 0");

    const std::string key = file + "\n" + mesh.Submesh() + "\n" + (mesh.CenterSubmesh() ? "1" : "0");
    auto cached = meshes_.find(key);
    if (cached == meshes_.end())
    {
      // A file Gazebo's MeshManager cannot read either is tolerated (MESH_MISSING); a <submesh> the
      // file does not have is not (SUBMESH_MISSING).
      const Clock::time_point start = Clock::now();
      std::string unreadable;
      TriangleMesh triangles;
      const MeshParts* parts = nullptr;
      try
      {
        if (mesh.Submesh().empty())
        {
          triangles = loadModel(file).mesh;
          ++mesh_files_;
        }
        else
        {
          parts = &meshParts(file);
        }
      }
      catch (const ModelLoadError& e)
      {
        unreadable = e.what();
      }
      if (parts != nullptr)
      {
        try
        {
          triangles = parts->submesh(file, mesh.Submesh(), mesh.CenterSubmesh());
        }
        catch (const ModelLoadError& e)
        {
          failAt(
              path_, where,
              "mesh uri " + quoted(uri) + ": " + e.what() + " (" + toleranceRule(SdfFault::SUBMESH_MISSING).why + ")");
        }
      }
      cached = meshes_.emplace(key, CachedMesh{ std::move(triangles), unreadable }).first;
      mesh_seconds_ += secondsSince(start);
    }
    if (!cached->second.unreadable.empty())
      return tolerateSdfFault(SdfFault::MESH_MISSING, path_,
                              where + ": mesh uri " + quoted(uri) + " cannot be read: " + cached->second.unreadable,
                              options_, model_);
    addTriangles(cached->second.triangles, pose * Eigen::Scaling(scale));
  }

  /// The parts of a mesh file, read once however many of its submeshes the world uses.
  const MeshParts& meshParts(const std::string& file)
  {
    auto cached = mesh_parts_.find(file);
    if (cached == mesh_parts_.end())
    {
      cached = mesh_parts_.emplace(file, loadMeshParts(file)).first;
      ++mesh_files_;
    }
    return cached->second;
  }

  const std::string path_;
  const std::string world_dir_;
  const ModelLoadOptions& options_;
  LoadedModel& model_;
  ExcludePatterns exclude_;
  StatePoses state_;
  const GazeboPaths paths_;
  struct CachedMesh
  {
    TriangleMesh triangles;
    std::string unreadable;  ///< the loader's error for a file that cannot be read
  };
  std::map<std::string, CachedMesh> meshes_;  ///< by file, submesh and centring, so each file is read once
  std::map<std::string, MeshParts> mesh_parts_;
  ParsedModelFiles model_files_;
  DetachedIncludes detached_;  ///< world-level includes placed here, not by sdformat
  ParsedSdf parsed_;
  // Children sdformat dropped as duplicates, loaded on their own (deques keep their addresses).
  std::deque<sdf::Model> standalone_models_;
  std::deque<sdf::Link> standalone_links_;
  std::deque<sdf::Collision> standalone_collisions_;
  std::deque<sdf::Visual> standalone_visuals_;
  double mesh_seconds_ = 0.0;
  std::size_t mesh_files_ = 0;
};

}  // namespace

void loadSdf(const std::string& path, const ModelLoadOptions& options, LoadedModel& model)
{
  atLoaderBoundary(path, "sdformat " SDF_VERSION_FULL " (or map_builder's SDF loader)",
                   [&]
                   {
                     std::lock_guard<std::mutex> lock(sdformatMutex());
                     // sdformat prints while its objects are built and looked at too, not only while it parses.
                     const SdformatOutputCapture quiet;
                     SdfReader(path, options, model).read();
                   });
}

}  // namespace detail

void releaseKeptModelFiles()
{
  std::lock_guard<std::mutex> lock(detail::sdformatMutex());
  detail::releaseKeptModelFiles();
}
}  // namespace map_builder::core
