#pragma once

#include "map_builder/core/dense_grid.h"

#include <octomap/OcTree.h>

#include <memory>

namespace map_builder::core
{
/**
 * The OctoMap of SPEC section 4: resolution g; every grid cell sets the leaf that contains its
 * centre — occupied cells at the clamping maximum log-odds, free cells at the clamping minimum —
 * then inner nodes are updated and the tree pruned. Space outside the grid stays unknown.
 *
 * When the origin is not a multiple of g, OctoMap's lattice is shifted from the grid by less
 * than g/2 (see isLatticeAligned()); each cell sets the leaf coordToKey() gives its centre. At a
 * shift of exactly half a cell, centres lie on leaf borders and rounding can send two cells to one
 * leaf (occupied wins) and leave a key between them unknown.
 *
 * Built top-down from a block pyramid over the grid, not cell by cell.
 * @throws GridSpecError for an invalid spec, a cell array of the wrong size, or a centre outside
 *         OctoMap's key range.
 */
std::unique_ptr<octomap::OcTree> toOcTree(const DenseGrid& grid);

/// True when every grid cell centre is the centre of an OctoMap leaf of resolution g (within 1e-9 g).
bool isLatticeAligned(const GridSpec& spec);

}  // namespace map_builder::core