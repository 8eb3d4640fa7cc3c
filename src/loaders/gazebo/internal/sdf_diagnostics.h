#pragma once

// Private to src/loaders: the errors sdformat 12 reports once it has read an SDF world, decided by
// the tolerance table (sdf_tolerance.h) and told to the user with the file, model and link.

#include <string>
#include <vector>

#include "loaders/gazebo/internal/sdf_parsing.h"
#include "map_builder/loaders/model_loader.h"

namespace map_builder::core
{
namespace detail
{
/**
 * Decides every error of `parsed.errors`. sdformat's errors of that stage carry no place, so
 * each is traced to its model, link, joint or geometry by loading that object again on its own
 * (Link::Load, Joint::Load, Geometry::Load, Model::Load and ValidateGraphs); an error found in a
 * geometry that is mapped (`source`) counts as a geometry fault.
 *
 * Each tolerated error goes to tolerateSdfFault(): "<path>: line <n>: model 'a::b' link 'l':
 * <sdformat's message> (tolerated: <why>)" (the included file before "line" when it is not
 * the world). Errors the table refuses are thrown first, all together.
 * @throws ModelLoadError naming `path` and the first errors the table refuses ("the SDF is not
 *         valid: ..."), or the first tolerated one under `options.strict_world`.
 */
void reviewSdfErrors(const ParsedSdf& parsed, const std::string& path, const ModelLoadOptions& options,
                     LoadedModel& model);

}  // namespace detail
}  // namespace map_builder::core
