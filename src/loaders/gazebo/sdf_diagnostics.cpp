// Tracing sdformat's errors to models, links and geometries, and deciding them (sdf_diagnostics.h).

#include "loaders/gazebo/internal/sdf_diagnostics.h"

#include <map>
#include <optional>
#include <utility>

#include "loaders/gazebo/internal/sdf_tolerance.h"
#include "loaders/internal/loaders_internal.h"
#include "map_builder/util/text.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
/// Where an error was found: the object's description and its element's file and line.
struct Place
{
  std::string where;  ///< "model 'a::b' link 'l'"
  std::string file;
  std::optional<int> line;
  bool in_geometry = false;
};

using ErrorKey = std::pair<int, std::string>;

ErrorKey keyOf(const sdf::Error& error)
{
  return { int(error.Code()), error.Message() };
}

/// `errors` without one occurrence of each error of `known`.
sdf::Errors without(sdf::Errors errors, const sdf::Errors& known)
{
  for (const sdf::Error& k : known)
    for (auto it = errors.begin(); it != errors.end(); ++it)
      if (keyOf(*it) == keyOf(k))
      {
        errors.erase(it);
        break;
      }
  return errors;
}

/// Heightmap textures and blends only colour the terrain; Gazebo's collision ignores them.
bool renderingOnly(const sdf::Error& error)
{
  return error.Message().compare(0, 18, "Heightmap texture ") == 0 ||
         error.Message().compare(0, 16, "Heightmap blend ") == 0 ||
         error.Message().find("heightmap texture") != std::string::npos ||
         error.Message().find("heightmap blend") != std::string::npos;
}

class Attribution
{
public:
  Attribution(const ParsedSdf& parsed, GeometrySource source) : parsed_(parsed), source_(source) {}

  void world(const sdf::World& world)
  {
    for (uint64_t m = 0; m < world.ModelCount(); ++m)
      model(*world.ModelByIndex(m), "");
  }

  /// Traces the errors of `model` and everything in it; returns all of them (Model::Load's).
  sdf::Errors model(const sdf::Model& model, const std::string& scope)
  {
    const std::string scoped = scope.empty() ? model.Name() : scope + "::" + model.Name();
    const std::string where = "model '" + scoped + "'";
    sdf::Errors inside;
    for (uint64_t l = 0; l < model.LinkCount(); ++l)
    {
      const sdf::Link& link = *model.LinkByIndex(l);
      const std::string link_where = where + " link '" + link.Name() + "'";
      sdf::Errors parts;
      for (uint64_t c = 0; c < link.CollisionCount(); ++c)
      {
        const sdf::Collision& collision = *link.CollisionByIndex(c);
        sdf::Collision alone;
        part(alone, collision.Element(), link_where + " collision '" + collision.Name() + "'",
             source_ == GeometrySource::COLLISION, parts);
      }
      for (uint64_t v = 0; v < link.VisualCount(); ++v)
      {
        const sdf::Visual& visual = *link.VisualByIndex(v);
        sdf::Visual alone;
        part(alone, visual.Element(), link_where + " visual '" + visual.Name() + "'", source_ == GeometrySource::VISUAL,
             parts);
      }
      sdf::Link alone;
      const sdf::Errors errors = link.Element() ? alone.Load(link.Element()) : sdf::Errors();
      add(without(errors, parts), link_where, link.Element(), false);
      inside.insert(inside.end(), errors.begin(), errors.end());
    }
    for (uint64_t j = 0; j < model.JointCount(); ++j)
    {
      const sdf::Joint& joint = *model.JointByIndex(j);
      sdf::Joint alone;
      const sdf::Errors errors = joint.Element() ? alone.Load(joint.Element()) : sdf::Errors();
      add(errors, where + " joint '" + joint.Name() + "'", joint.Element(), false);
      inside.insert(inside.end(), errors.begin(), errors.end());
    }
    for (uint64_t n = 0; n < model.ModelCount(); ++n)
    {
      const sdf::Errors errors = this->model(*model.ModelByIndex(n), scoped);
      inside.insert(inside.end(), errors.begin(), errors.end());
    }
    sdf::Model alone;
    const sdf::Errors all = model.Element() ? alone.Load(model.Element(), sdf::ParserConfig()) : sdf::Errors();
    add(without(all, inside), where, model.Element(), false);
    add(model.ValidateGraphs(), where, model.Element(), false);
    return all;
  }

  /// The place of `error`, if it was traced (each traced error answers for one reported error).
  std::optional<Place> take(const sdf::Error& error)
  {
    auto found = places_.find(keyOf(error));
    if (found == places_.end())
      return std::nullopt;
    Place place = found->second;
    places_.erase(found);
    return place;
  }

private:
  /// Traces the errors of a collision or visual: those of its <geometry> first, then the rest (its surface, material).
  template <typename Part>
  void part(Part& alone, const sdf::ElementPtr& element, const std::string& where, bool mapped, sdf::Errors& parts)
  {
    if (!element)
      return;
    const sdf::Errors geometry = geometryErrors(element);
    add(geometry, where, element, mapped);
    const sdf::Errors all = alone.Load(element);
    add(without(all, geometry), where, element, false);
    parts.insert(parts.end(), all.begin(), all.end());
  }

  sdf::Errors geometryErrors(const sdf::ElementPtr& element) const
  {
    if (!element || !element->HasElement("geometry"))
      return {};
    sdf::Geometry geometry;
    return geometry.Load(element->FindElement("geometry"));
  }

  void add(const sdf::Errors& errors, const std::string& where, const sdf::ElementPtr& element, bool mapped)
  {
    for (const sdf::Error& error : errors)
    {
      Place place;
      place.where = where;
      if (element)
      {
        place.file = parsed_.original(element->FilePath());
        place.line = element->LineNumber();
      }
      place.in_geometry = mapped && !renderingOnly(error);
      places_.emplace(keyOf(error), place);
    }
  }

  const ParsedSdf& parsed_;
  const GeometrySource source_;
  std::multimap<ErrorKey, Place> places_;
};

}  // namespace

void reviewSdfErrors(const ParsedSdf& parsed, const std::string& path, const ModelLoadOptions& options,
                     LoadedModel& model)
{
  if (parsed.errors.empty())
    return;
  Attribution attribution(parsed, options.geometry_source);
  for (uint64_t w = 0; w < parsed.root.WorldCount(); ++w)
    attribution.world(*parsed.root.WorldByIndex(w));
  if (parsed.root.Model() != nullptr)
    attribution.model(*parsed.root.Model(), "");

  sdf::Errors refused;
  std::vector<std::pair<SdfFault, std::string>> tolerated;
  for (const sdf::Error& error : parsed.errors)
  {
    const std::optional<Place> traced = attribution.take(error);
    Place place = traced ? *traced : Place();
    if (!traced)
    {
      place.file = error.FilePath() ? *error.FilePath() : path;
      place.line = error.LineNumber();
    }
    const SdfFault fault = domFault(error.Code(), place.in_geometry);
    const std::string message = (place.where.empty() ? "" : place.where + ": ") + clippedMessage(error.Message());
    if (toleranceRule(fault).decision == Tolerance::ERROR)
    {
      refused.push_back(place.line ? sdf::Error(error.Code(), message, place.file, *place.line)
                                   : sdf::Error(error.Code(), message, place.file));
      continue;
    }
    const std::string at = faultPlace(place.file, place.line, path);
    tolerated.emplace_back(fault, (at.empty() ? "" : at + ": ") + message);
  }
  if (!refused.empty())
    throw modelLoadError(path, "the SDF is not valid: " + describeErrors(refused));
  for (const auto& [fault, what] : tolerated)
    tolerateSdfFault(fault, path, what, options, model);
}

}  // namespace detail
}  // namespace map_builder::core
