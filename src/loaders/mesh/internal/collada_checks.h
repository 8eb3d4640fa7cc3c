#pragma once

// Private to src/loaders: COLLADA documents checked before assimp 5.2 reads them, for what assimp
// does not check or checks only after it allocated (code/AssetLib/Collada/ColladaParser.cpp,
// ColladaLoader.cpp). Each check refuses only what assimp would also fail on, read out of bounds
// with, silently turn into other geometry, or exhaust memory or the stack with; a file that
// passes is read by assimp as before.
//
// 1. <p> index lists hold integers only (assimp's reader never ends a list with another
//    character: a 1.5 kB file took 5 GB), and no negative index (ReadPrimitives() clamps it to 0:
//    a triangle 0 1 -1 becomes the segment 0 1 0).
// 2. A data array (<float_array>, <Name_array>, <IDREF_array>) holds the `count` values it
//    declares: ReadDataArray() reserves `count` values before it reads them (a
//    <float_array count="2000000000"> with 3 numbers reserved 8 GB).
// 3. An <accessor> reads inside its array: offset + (count - 1) * stride + params <= the array's
//    count (ExtractDataObjectFromChannel() checks an index against the accessor's count only, and
//    reads the array unchecked).
// 4. Declared primitive and weight counts fit the file: ReadPrimitives() reserves
//    count * (indices per primitive) * (largest <input> offset + 1) indices, ReadControllerWeights()
//    `count` and the sum of its <vcount> entries; each index takes at least 2 bytes of text
//    (a digit and a separator), so a count beyond half the file's length is refused.
// 5. The node graph assimp builds is finite and bounded: an <instance_node> that reaches its own
//    node again (directly or through other nodes) would have BuildHierarchy() recurse until the
//    stack overflows; nodes nested (or instanced within each other) deeper than
//    MAX_COLLADA_NODE_DEPTH levels, or instancing that expands to more than MAX_COLLADA_NODES nodes
//    (each instance is a copy: ten levels of two instances each are 1024 copies), are refused too.
//    Instances resolve as assimp resolves them (ResolveNodeInstances(): the node library by id,
//    then the scene's nodes by name or id).

#include <cstddef>
#include <string>
#include <vector>

#include "loaders/mesh/internal/collada_markup.h"

namespace map_builder::core
{
namespace detail
{
/// Deepest node hierarchy (nesting and instancing together) accepted; model files nest a few dozen.
constexpr std::size_t MAX_COLLADA_NODE_DEPTH = 256;
/// Most scene nodes, every instance counted as a copy, accepted (assimp's aiNode is about 1.1 kB).
constexpr std::size_t MAX_COLLADA_NODES = 100000;

/**
 * Checks 1 to 5 above on the COLLADA document `text` of file `path`, `tokens` its markup.
 * @throws ModelLoadError naming the file, the element and its line, the value and the reason.
 */
void checkColladaDocument(const std::string& path, const std::string& text, const std::vector<Token>& tokens);

}  // namespace detail
}  // namespace map_builder::core
