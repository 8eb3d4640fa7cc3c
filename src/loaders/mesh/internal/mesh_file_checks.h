#pragma once

// Private to src/loaders: the sizes a mesh file declares, checked against what the file holds
// before assimp 5.2 allocates for them. assimp sizes its buffers from the headers: a 100-byte PLY
// that declares 2e9 vertices has it allocate 24 GB (aiVector3D[2e9]) before it finds the data
// missing, a GLB chunk header of 4 GiB a 4 GiB string. A file whose declared counts its own bytes
// cannot hold is refused with the count, what it needs and the file's length; files whose counts
// fit are handed to assimp unchanged, so every file assimp read before gives the same triangles.
//
// - PLY (a file that starts with "ply"): every `element NAME N` of the header needs N times its
//   smallest instance after the header: in a binary file the sum of its scalar properties' sizes
//   and its lists' count sizes, in an ASCII file one line with a token (at least one character and
//   a separator) per property; an element without properties at least one byte (assimp still
//   reserves 24 bytes per instance). Then every list of the data is walked: a binary list's count
//   times its item size must fit in the bytes left, an ASCII list's count in the tokens left on its
//   line (assimp sizes the list from the count before it reads the line; a negative count is 4e9).
// - Binary STL (a .stl that is not ASCII, see below): 84 + 50 N bytes for the N triangles of its
//   header. Fewer is refused (Gazebo 11's STLLoader::ReadBinary and rviz's STLLoader refuse it too).
//   More is accepted, the bytes after the last triangle ignored, as Gazebo and rviz do; assimp
//   alone would refuse such a file or read it as ASCII, so its first 84 + 50 N bytes are what assimp
//   is given. ASCII, as rviz decides (ogre_helpers/stl_loader.cpp): it starts with "solid" and
//   holds "endsolid", or (a truncated ASCII file) starts with "solid" and its first 512 bytes are text.
// - GLB (a file that starts with "glTF"): the header's total length and every chunk's length must
//   lie within the file (glTF 2.0 specification, section 4.4 "Binary glTF Layout"); glTF 1.0's
//   binary header likewise for its scene length.

#include <cstddef>
#include <string>

namespace map_builder::core
{
namespace detail
{
/// What checkMeshFileSizes() decided for a file that passed.
struct MeshFileSizes
{
  /// A binary STL with bytes after its last triangle: assimp is given the first `serve_bytes` bytes.
  bool truncate = false;
  std::size_t serve_bytes = 0;
};

/**
 * Checks the declared sizes of `path` (PLY, binary STL, GLB; other files pass untouched); `ext` is
 * its lower-case extension. @throws ModelLoadError naming the file, the element or chunk, the
 * declared count, what it needs and the file's length.
 */
MeshFileSizes checkMeshFileSizes(const std::string& path, const std::string& ext);

}  // namespace detail
}  // namespace map_builder::core
