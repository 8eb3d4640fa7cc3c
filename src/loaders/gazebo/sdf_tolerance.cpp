// The tolerance table of SDF loads (see sdf_tolerance.h). Gazebo 11 reads worlds with sdformat 9
// and TinyXML and builds its physics from the SDF elements, so the checks sdformat 12 makes when
// it builds its objects (inertia, joints, frame graphs, materials, ...) never stop Gazebo 11;
// they stop map_builder only where the collision geometry itself would be unknown.

#include "loaders/gazebo/internal/sdf_tolerance.h"

#include <filesystem>
#include <iterator>
#include <set>
#include <vector>

#include "loaders/internal/loaders_internal.h"
#include "map_builder/util/text.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
// clang-format off
const ToleranceRule TOLERANCE_TABLE[] = {
  { SdfFault::MALFORMED_XML, Tolerance::ERROR,
    "XML that is not well-formed", "FILE_READ (tinyxml2's error and line)",
    "the file's content is unknown" },
  { SdfFault::TINYXML_LENIENCY, Tolerance::WARNING,
    "an XML declaration after a comment, an unquoted attribute value", "FILE_READ (XML_ERROR_PARSING_DECLARATION, "
    "XML_ERROR_PARSING_ATTRIBUTE)",
    "Gazebo 11 reads SDF with TinyXML, which accepts both; the file is read as TinyXML reads it" },
  { SdfFault::VALUE_IN_GEOMETRY, Tolerance::ERROR,
    "a value sdformat cannot read, or out of its range, inside <geometry>, in a <pose>, an <include> or a <state> "
    "pose or scale", "ELEMENT_INVALID",
    "the shape or its place would be unknown" },
  { SdfFault::VALUE_ELSEWHERE, Tolerance::WARNING,
    "the same anywhere else (friction, contact, sensor noise, camera clip, light, ...)", "ELEMENT_INVALID",
    "the element changes no collision geometry and sdformat 9 checks no ranges; it is left out, sdformat's "
    "default is used" },
  { SdfFault::INCLUDE_UNRESOLVED, Tolerance::ERROR,
    "an <include> whose URI resolves to nothing, or to a file that cannot be read", "URI_LOOKUP, FILE_READ",
    "a whole model would be missing" },
  { SdfFault::PLACEMENT, Tolerance::ERROR,
    "an <include> that cannot be placed or merged as written", "MODEL_PLACEMENT_FRAME_INVALID, "
    "MERGE_INCLUDE_UNSUPPORTED, NESTED_MODELS_UNSUPPORTED",
    "the included model's place or content would be unknown" },
  { SdfFault::PARSE_OTHER, Tolerance::ERROR,
    "any other fault that stops sdformat reading the file (a missing required element, an unknown version)",
    "ELEMENT_MISSING, ATTRIBUTE_MISSING, ... while reading",
    "sdformat builds nothing to map" },
  { SdfFault::GEOMETRY_INVALID, Tolerance::ERROR,
    "an element or attribute fault inside a mapped <geometry> (a <submesh> without <name>, ...)",
    "ELEMENT_MISSING, ELEMENT_INVALID, ELEMENT_INCORRECT_TYPE, ATTRIBUTE_*",
    "the shape would be unknown (sdformat substitutes a default shape)" },
  { SdfFault::INERTIA, Tolerance::WARNING,
    "invalid inertia", "LINK_INERTIA_INVALID",
    "mass and inertia are physics only; Gazebo 11 builds links from the SDF elements and never stops on this check" },
  { SdfFault::JOINT, Tolerance::WARNING,
    "a joint whose parent or child is no frame of the model, or both the same", "JOINT_CHILD_LINK_INVALID, "
    "JOINT_PARENT_LINK_INVALID, JOINT_PARENT_SAME_AS_CHILD",
    "joints move links only in simulation; links are placed by their poses" },
  { SdfFault::FRAME_GRAPH, Tolerance::WARNING,
    "frame and pose graph faults", "FRAME_ATTACHED_TO_*, POSE_RELATIVE_TO_*, MODEL_CANONICAL_LINK_INVALID",
    "a pose the graph cannot resolve is taken relative to its parent, as Gazebo 11 does for SDF before 1.7" },
  { SdfFault::NAMES, Tolerance::WARNING,
    "a reserved or duplicate name", "RESERVED_NAME, DUPLICATE_NAME",
    "names change no geometry; Gazebo 11 loads every element of a duplicate name, and so is each mapped" },
  { SdfFault::MODEL_WITHOUT_LINK, Tolerance::WARNING,
    "a non-static model without a link", "MODEL_WITHOUT_LINK",
    "it has no geometry to map" },
  { SdfFault::ELEMENT_ELSEWHERE, Tolerance::WARNING,
    "an element or attribute fault outside geometry: a material <script> without <uri>, sensors, plugins, physics, "
    "lights, joint axes", "ELEMENT_MISSING, ELEMENT_INVALID, ELEMENT_INCORRECT_TYPE, ATTRIBUTE_*",
    "it changes no collision geometry" },
  { SdfFault::DEPRECATED, Tolerance::WARNING,
    "a deprecated element, attribute or version", "ELEMENT_DEPRECATED, ATTRIBUTE_DEPRECATED, VERSION_DEPRECATED",
    "sdformat still reads it" },
  { SdfFault::MESH_MISSING, Tolerance::WARNING,
    "a mesh file that cannot be found (also one named in another letter case) or read", "none (map_builder's own "
    "lookup, GazeboPaths; assimp's or Coin3D's error)",
    "Gazebo 11 logs an error and loads the rest: the collision is left out of the map, as Gazebo simulates the "
    "world without it" },
  { SdfFault::SUBMESH_MISSING, Tolerance::ERROR,
    "a <submesh> the mesh file does not have", "none (the file's COLLADA node names)",
    "Gazebo 11 refuses the model" },
  { SdfFault::UNKNOWN, Tolerance::ERROR,
    "an error code this table does not know", "any other",
    "refused rather than guessed" },
};
// clang-format on

/// Elements whose <pose> places mapped geometry.
const std::set<std::string>& placedElements()
{
  static const std::set<std::string> placed = { "world", "model", "link", "collision", "visual", "frame", "include" };
  return placed;
}

}  // namespace

const ToleranceRule& toleranceRule(SdfFault fault)
{
  for (const ToleranceRule& rule : TOLERANCE_TABLE)
    if (rule.fault == fault)
      return rule;
  return TOLERANCE_TABLE[std::size(TOLERANCE_TABLE) - 1];
}

SdfFault domFault(sdf::ErrorCode code, bool in_geometry)
{
  using sdf::ErrorCode;
  switch (code)
  {
    case ErrorCode::FILE_READ:
    case ErrorCode::URI_LOOKUP:
    case ErrorCode::URI_INVALID:
    case ErrorCode::DIRECTORY_NONEXISTANT:
      return SdfFault::INCLUDE_UNRESOLVED;
    case ErrorCode::MODEL_PLACEMENT_FRAME_INVALID:
    case ErrorCode::MERGE_INCLUDE_UNSUPPORTED:
    case ErrorCode::NESTED_MODELS_UNSUPPORTED:
      return SdfFault::PLACEMENT;
    case ErrorCode::LINK_INERTIA_INVALID:
      return SdfFault::INERTIA;
    case ErrorCode::JOINT_CHILD_LINK_INVALID:
    case ErrorCode::JOINT_PARENT_LINK_INVALID:
    case ErrorCode::JOINT_PARENT_SAME_AS_CHILD:
      return SdfFault::JOINT;
    case ErrorCode::FRAME_ATTACHED_TO_INVALID:
    case ErrorCode::FRAME_ATTACHED_TO_CYCLE:
    case ErrorCode::FRAME_ATTACHED_TO_GRAPH_ERROR:
    case ErrorCode::POSE_RELATIVE_TO_INVALID:
    case ErrorCode::POSE_RELATIVE_TO_CYCLE:
    case ErrorCode::POSE_RELATIVE_TO_GRAPH_ERROR:
    case ErrorCode::MODEL_CANONICAL_LINK_INVALID:
      return SdfFault::FRAME_GRAPH;
    case ErrorCode::RESERVED_NAME:
    case ErrorCode::DUPLICATE_NAME:
      return SdfFault::NAMES;
    case ErrorCode::MODEL_WITHOUT_LINK:
      return SdfFault::MODEL_WITHOUT_LINK;
    case ErrorCode::ELEMENT_MISSING:
    case ErrorCode::ELEMENT_INVALID:
    case ErrorCode::ELEMENT_INCORRECT_TYPE:
    case ErrorCode::ATTRIBUTE_MISSING:
    case ErrorCode::ATTRIBUTE_INVALID:
    case ErrorCode::ATTRIBUTE_INCORRECT_TYPE:
      return in_geometry ? SdfFault::GEOMETRY_INVALID : SdfFault::ELEMENT_ELSEWHERE;
    case ErrorCode::ELEMENT_DEPRECATED:
    case ErrorCode::ATTRIBUTE_DEPRECATED:
    case ErrorCode::VERSION_DEPRECATED:
      return SdfFault::DEPRECATED;
    default:
      return SdfFault::UNKNOWN;
  }
}

bool shapesGeometry(const std::string& path)
{
  const std::vector<std::string> names = splitNonEmpty(path, '/');
  for (std::size_t n = 0; n < names.size(); ++n)
  {
    if (names[n] == "geometry" || names[n] == "include")
      return true;
    if (names[n] == "state")
    {
      // <state><model>...<pose>, <scale>, <link><pose>: Gazebo moves and scales models by them.
      const std::string& last = names.back();
      return last == "pose" || last == "scale";
    }
  }
  if (names.size() >= 2 && names.back() == "pose")
    return placedElements().count(names[names.size() - 2]) > 0;
  return false;
}

bool xmlPathShapesGeometry(const std::string& xml_path)
{
  // "/sdf/model[@name=\"a/b\"]/link[0]/pose": names end at '[' or '/', predicates may hold '/'.
  std::string names;
  for (std::size_t i = 0; i < xml_path.size(); ++i)
  {
    if (xml_path[i] == '[')
    {
      bool quoted = false;
      for (++i; i < xml_path.size() && (quoted || xml_path[i] != ']'); ++i)
        quoted = xml_path[i] == '"' ? !quoted : quoted;
      continue;
    }
    names += xml_path[i];
  }
  return shapesGeometry(names);
}

bool droppableElement(const std::string& path)
{
  return !shapesGeometry(path);
}

std::string faultPlace(const std::string& file, const std::optional<int>& line, const std::string& world)
{
  namespace fs = std::filesystem;
  std::error_code error;
  const bool is_world =
      file.empty() || fs::absolute(file, error).lexically_normal() == fs::absolute(world, error).lexically_normal();
  const std::string where = is_world ? "" : file;
  if (!line)
    return where;
  return where + (where.empty() ? "" : " ") + "line " + std::to_string(*line);
}

void tolerateSdfFault(SdfFault fault, const std::string& world, const std::string& what,
                      const ModelLoadOptions& options, LoadedModel& model)
{
  tolerateFault(world, what, options, model, toleranceRule(fault).why);
}

}  // namespace detail
}  // namespace map_builder::core
