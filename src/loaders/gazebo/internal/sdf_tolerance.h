#pragma once

// Private to src/loaders: what an SDF load does with each fault sdformat 12 reports, and with a
// mesh it cannot load — refuse the world, or map it with a warning — decided once, in one table
// (sdf_tolerance.cpp, mirrored in the "What is tolerated" table of doc/gazebo_worlds.md). The rule:
// the map holds the collision geometry Gazebo 11 simulates; a fault that leaves that geometry
// unknown is an error, any other a warning.

#include <optional>
#include <sdf/Error.hh>
#include <string>

#include "map_builder/loaders/model_loader.h"

namespace map_builder::core
{
namespace detail
{
/// The faults the table decides, one per row.
enum class SdfFault
{
  MALFORMED_XML,       ///< XML tinyxml2 cannot read, beyond the TinyXML leniencies
  TINYXML_LENIENCY,    ///< an XML declaration after a comment, an unquoted attribute value
  VALUE_IN_GEOMETRY,   ///< a value sdformat cannot read or that breaks its range, where it shapes or places geometry
  VALUE_ELSEWHERE,     ///< the same anywhere else (friction, sensor noise, camera clip, light, ...)
  INCLUDE_UNRESOLVED,  ///< an <include> whose URI resolves to nothing, or to a file that cannot be read
  PLACEMENT,           ///< an <include> that cannot be placed or merged as written
  PARSE_OTHER,         ///< any other fault that stops sdformat building the world
  GEOMETRY_INVALID,    ///< an element fault inside a mapped <geometry> found when sdformat builds its objects
  INERTIA,             ///< LINK_INERTIA_INVALID
  JOINT,               ///< a joint's parent or child that is not a frame of the model
  FRAME_GRAPH,         ///< frame and pose graph faults (attached_to, relative_to, canonical link)
  NAMES,               ///< reserved or duplicate names
  MODEL_WITHOUT_LINK,  ///< a non-static model with no link
  ELEMENT_ELSEWHERE,   ///< element and attribute faults outside geometry: materials, sensors, plugins, physics, lights
  DEPRECATED,          ///< deprecated elements, attributes and versions
  MESH_MISSING,        ///< a mesh file that cannot be found (GazeboPaths) or read
  SUBMESH_MISSING,     ///< a <submesh> the mesh file does not have
  UNKNOWN,             ///< an error code this table does not know
};

enum class Tolerance
{
  ERROR,    ///< the world is refused with the fault's message
  WARNING,  ///< the world is mapped; the warning names the file, model and link and the fault
};

/// One row of the table.
struct ToleranceRule
{
  SdfFault fault;
  Tolerance decision;
  const char* what;   ///< the fault in words
  const char* codes;  ///< the sdformat 12 ErrorCode values it covers
  const char* why;    ///< the reason for the decision, shown in warnings as "(tolerated: <why>)"
};

/// The row of `fault`.
const ToleranceRule& toleranceRule(SdfFault fault);

/**
 * The fault of an error sdformat 12 reports after it has built the world's objects (the
 * "DOM" stage), `in_geometry` when it was found in a geometry that is mapped.
 */
SdfFault domFault(sdf::ErrorCode code, bool in_geometry);

/**
 * Whether an element at `path` (element names from the file's top down, '/'-separated,
 * "sdf/world/model/link/collision/surface/friction/ode/mu") shapes or places mapped geometry:
 * anything inside <geometry>, a <pose> of a world, model, link, collision, visual, frame or
 * include, an <include>'s own children, a <state> model or link pose and a <state> scale.
 */
bool shapesGeometry(const std::string& path);

/// shapesGeometry() for sdformat's XmlPath form ("/sdf/model[@name=\"m\"]/link[@name=\"l\"]/pose").
bool xmlPathShapesGeometry(const std::string& xml_path);

/// !shapesGeometry(path): such an element may be dropped to read the rest (VALUE_ELSEWHERE).
bool droppableElement(const std::string& path);

/**
 * Where a fault is, as its warning says it: "line 12" in the world file `world` itself,
 * "<file> line 12" in a file it includes, "<file>" (or "" for the world) without a line.
 */
std::string faultPlace(const std::string& file, const std::optional<int>& line, const std::string& world);

/**
 * A fault of a WARNING row of the table in the world `world`: tolerateFault() with the row's
 * reason, so it is listed and counted with every other tolerated fault and refused under
 * `strict_world`. `what` says where the fault is (faultPlace(), model, link) and what it is.
 * @throws ModelLoadError naming `world` when `options.strict_world`.
 */
void tolerateSdfFault(SdfFault fault, const std::string& world, const std::string& what,
                      const ModelLoadOptions& options, LoadedModel& model);

}  // namespace detail
}  // namespace map_builder::core
