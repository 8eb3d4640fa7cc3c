#pragma once

// Private to src/loaders: COLLADA text that assimp 5.2 refuses but Gazebo 11's ColladaLoader reads,
// rewritten into what assimp accepts before assimp sees it. Only text that carries no geometry is
// touched, and a file that needs none of the rules is handed to assimp as it is (the rewrite is
// not even made), so every file assimp already reads gives exactly the triangles it gave.
//
// The rules, each with what Gazebo 11 does (gazebo-classic gazebo/common/ColladaLoader.cc, 11.10)
// and why assimp 5.2 fails (code/AssetLib/Collada/ColladaParser.cpp, ColladaLoader.cpp):
//
// 1. White space at the start of a <color>: ColladaLoader reads the file with TinyXML, whose
//    GetText() is trimmed (condenseWhiteSpace), then lexical_casts the colour; assimp parses the
//    raw text with fast_atoreal_move, which throws on a leading blank ("Cannot parse string
//    \" 0.3 ...\" as a real number"). AWS RoboMaker's hospital curtains are written so.
// 2. An <image> that names no file and holds no data (its <init_from> commented out, or empty):
//    ColladaLoader skips a texture without <init_from>; assimp refuses the whole file ("Invalid
//    texture, no data or file reference given"), and an empty <init_from/> trips an assertion that
//    aborts the process in Debian's build. The image is dropped.
// 3. <instance_camera> / <instance_light> of nodes that share a name: ColladaLoader's LoadNode()
//    reads only geometry, controller and node instances; assimp names cameras and lights after
//    their node and its validation step refuses the scene for two of one name. The instances of
//    the kind that clashes are dropped.
// 4. A comment between the children of <vertices>: ColladaLoader looks its <input>s up with
//    FirstChildElement(); assimp's ReadVertexData() walks every child node, comments too
//    ("Unexpected sub element <> in tag <vertices>"). The comment is dropped.

#include <cstddef>
#include <string>
#include <vector>

#include "loaders/mesh/internal/collada_markup.h"

namespace map_builder::core
{
namespace detail
{
/// One rewrite made by relaxColladaForAssimp(): the rule's number (1 to 4 above) and its line.
struct ColladaRelaxation
{
  int rule = 0;
  std::size_t line = 0;  ///< 1-based line of the file where the rewritten text started
};

/**
 * The COLLADA document `text` with rules 1 to 4 applied, into `relaxed`. Returns false, leaving
 * `relaxed` empty, when no rule applies (the usual case: assimp then reads the file itself).
 */
bool relaxColladaForAssimp(const std::string& text, std::string& relaxed, std::vector<ColladaRelaxation>& applied);

/// The same with the markup of `text` already found (tokenize(text)).
bool relaxColladaForAssimp(const std::string& text, const std::vector<Token>& tokens, std::string& relaxed,
                           std::vector<ColladaRelaxation>& applied);

}  // namespace detail
}  // namespace map_builder::core
