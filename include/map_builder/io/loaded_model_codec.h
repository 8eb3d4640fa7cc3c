#pragma once

// A LoadedModel as bytes and back, every field bit for bit: the payload of a load cache entry,
// and what a worker process that loads a model hands back to its parent.

#include <cstddef>
#include <cstdint>
#include <string>

#include "map_builder/geometry/loaded_model.h"

namespace map_builder::core
{
/// Version of the byte layout below; a change of the layout changes it.
constexpr std::uint32_t LOADED_MODEL_CODEC_VERSION = 1;

/**
 * The bytes of `model`, little-endian whatever the host, no padding:
 *
 * | bytes | field |
 * | --- | --- |
 * | 4 | "MBLM" |
 * | 4 | LOADED_MODEL_CODEC_VERSION (uint32) |
 * | s | path, name, format: each a string (uint64 byte count, then the bytes) |
 * | 8 | degenerate_triangles (uint64) |
 * | 8 + 72 T | triangle count T (uint64), then per triangle 3 vertices x y z (float64 each) |
 * | 8 + P (48 + s) | plane count P, then per plane point x y z, normal x y z (float64) and source (string) |
 * | 8 + s E | excluded_models: count, strings |
 * | 8 + s W | warnings: count, strings |
 * | 8 + S (s + 8 + s) | stages: count, then name (string), seconds (float64), detail (string) |
 * | 8 | load_seconds (float64) |
 *
 * Doubles are stored as their IEEE 754 bits, so NaNs, signed zeros and every last bit come back.
 */
std::string encodeLoadedModel(const LoadedModel& model);

/**
 * The model `encodeLoadedModel()` wrote into `data`. Nothing in the bytes is trusted: every count
 * is checked against the bytes left before anything is allocated.
 * @throws MapBuilderError "<source>: <what is wrong>": another magic or version, a field that runs past
 *         the end (naming it, the bytes it needs and the bytes left), or bytes left over.
 */
LoadedModel decodeLoadedModel(const void* data, std::size_t size, const std::string& source);

}  // namespace map_builder::core
