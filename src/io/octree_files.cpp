// OctoMap files, `.bt` (binary) and `.ot` (full), from a tree or from a serialised payload.

#include <sstream>

#include "io/internal/map_files_internal.h"
#include "map_builder/io/map_files.h"
#include "map_builder/octomap/octree_stream.h"
#include "map_builder/util/atomic_file.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"

namespace map_builder::core
{
namespace
{
// The header is written here rather than by writeBinaryConst()/write(): those print to stderr
// (the core never prints) and round the resolution to 6 digits. Readers match the first line.
std::string octomapHeader(bool binary, const std::string& id, std::uint64_t size, double resolution)
{
  return std::string(binary ? "# Octomap OcTree binary file" : "# Octomap OcTree file") +
         "\n# (feel free to add / change comments, but leave the first line as it is!)\n#\nid " + id + "\nsize " +
         std::to_string(size) + "\nres " + formatRoundTrip(resolution) + "\ndata\n";
}
}  // namespace

namespace detail
{
void checkOctomapPayload(const std::string& path, const OctomapPayload& payload, bool binary)
{
  if (!binary && payload.full.empty() && !payload.binary.empty())
    binary = true;
  const PayloadBytes& data = binary ? payload.binary : payload.full;
  const bool consistent = payload.node_count > 0 && payload.resolution > 0.0 &&
                          (binary ? !data.empty() && data.size() % 2 == 0 && data.size() / 2 < payload.node_count
                                  : data.size() == (sizeof(float) + 1) * payload.node_count);
  if (!consistent)
    throw MapBuilderError("cannot write " + path + ": the OctoMap payload holds " + std::to_string(data.size()) +
                          " bytes of " + (binary ? "binary" : "full") + " data for " +
                          std::to_string(payload.node_count) + " nodes");
}
}  // namespace detail

void writeOctomapFile(const std::string& path, const octomap::OcTree& tree, bool binary)
{
  std::ostringstream stream;
  stream << octomapHeader(binary, tree.getTreeType(), tree.size(), tree.getResolution());
  if (binary)
    tree.writeBinaryData(stream);
  else
    tree.writeData(stream);
  if (!stream)
    throw MapBuilderError("cannot write " + path + ": OctoMap failed to serialise the tree");
  writeFileAtomically(path, stream.str());
}

void writeOctomapFile(const std::string& path, const OctomapPayload& payload, bool binary)
{
  detail::checkOctomapPayload(path, payload, binary);
  writeFileAtomically(path,
                      [&](AtomicFile& file)
                      {
                        file.write(octomapHeader(binary, OCTOMAP_TREE_ID, payload.node_count, payload.resolution));
                        const PayloadBytes& data = binary ? payload.binary : payload.full;
                        if (binary || !data.empty())
                          file.write(data.data(), data.size());
                        else
                          expandFullStream(
                              payload, [&](const std::int8_t* piece, std::size_t size) { file.write(piece, size); });
                      });
}

}  // namespace map_builder::core
