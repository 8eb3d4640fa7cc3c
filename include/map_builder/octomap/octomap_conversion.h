#pragma once

#include <octomap/OcTree.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "map_builder/geometry/dense_grid.h"
#include "map_builder/geometry/headroom_array.h"

namespace map_builder::core
{
/**
 * The OctoMap of doc/contract.md section 4: resolution g; every grid cell sets the leaf that contains its
 * centre — occupied cells at the clamping maximum log-odds, free cells at the clamping minimum —
 * then inner nodes are updated and the tree pruned. Space outside the grid stays unknown.
 *
 * When the origin is not a multiple of g, OctoMap's lattice is shifted from the grid by less
 * than g/2 (see isLatticeAligned()); each cell sets the leaf coordToKey() gives its centre. At a
 * shift of exactly half a cell, centres lie on leaf borders and rounding can send two cells to one
 * leaf (occupied wins) and leave a key between them unknown.
 *
 * Read back from serializeOctomap()'s full payload, not built cell by cell.
 * @throws GridSpecError for an invalid spec, a cell array of the wrong size, or a centre outside
 *         OctoMap's key range.
 */
std::unique_ptr<octomap::OcTree> toOcTree(const DenseGrid& grid);

/// The tree id of every OctoMap built here: octomap_msgs/Octomap.id and the `id` line of .bt/.ot files.
constexpr const char* OCTOMAP_TREE_ID = "OcTree";

/**
 * The tree toOcTree() builds, serialised: the `data` of the `octomap_binary` and `octomap_full`
 * messages and the payload of `.bt` / `.ot` files. Int8 bytes, as octomap_msgs/Octomap.data holds
 * them; with headroom in front (OctomapHeadroom) a message is written around a payload in place.
 */
struct OctomapPayload
{
  double resolution = 0.0;       ///< g [m]: the message's `resolution`, the files' `res`
  std::uint64_t node_count = 0;  ///< OcTree::size() (inner nodes too): the files' `size`
  /// The grid's occupied cells (serializeOctomap() counts them as it reads the grid).
  std::uint64_t occupied_cells = 0;
  PayloadBytes binary;  ///< byte for byte OcTree::writeBinaryData(); empty if not asked for
  PayloadBytes full;    ///< byte for byte OcTree::writeData(); empty if not asked for
};

/// Free bytes to keep in front of each payload (HeadroomArray), for the header of its message.
struct OctomapHeadroom
{
  std::size_t binary = 0;
  std::size_t full = 0;
};

/**
 * Serialises the OctoMap of toOcTree(grid) without creating a node: `binary` gets
 * writeBinaryData()'s 2 bits per child, depth first (2 bytes per inner node); `full` gets
 * writeData()'s float log-odds and child bit mask per node, depth first (5 bytes per node, native
 * byte order as OctoMap writes it). The grid is read once, into one occupancy bit mask per 2^3 key
 * block; the tree is reduced from those per key-aligned tile of 64^3 keys, counted, and each tile
 * then writes its nodes into the streams, which are allocated once at their exact size. The cost
 * grows with the cells read and the nodes written, whatever the lattice shift.
 * @param binary, full which payloads to produce; node_count and resolution are always set.
 * @param threads 0 = all cores; tiles are reduced and written on that many threads. The bytes never
 *        depend on it.
 * @param headroom free bytes in front of each payload.
 * @throws GridSpecError as toOcTree().
 */
OctomapPayload serializeOctomap(const DenseGrid& grid, bool binary = true, bool full = true, int threads = 0,
                                const OctomapHeadroom& headroom = OctomapHeadroom());

/// True when every grid cell centre is the centre of an OctoMap leaf of resolution g (within 1e-9 g).
bool isLatticeAligned(const GridSpec& spec);

}  // namespace map_builder::core