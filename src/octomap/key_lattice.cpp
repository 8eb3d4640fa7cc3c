// The key lattice: which OctoMap key each grid cell centre has, per axis, as
// OcTreeBaseImpl::coordToKeyChecked() gives it (OctoMap's include/octomap/OcTreeBaseImpl.h), and which
// cells each key holds. Off the half-cell shift a key holds one cell; at it, floor rounding can give
// two neighbouring cells one key and leave the next key empty, and every reader of the grid goes
// through these tables rather than assuming one cell a key. isLatticeAligned() tells the two cases
// apart for the callers.

#include "octomap/internal/key_lattice.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <sstream>

#include "map_builder/octomap/octomap_conversion.h"
#include "map_builder/util/errors.h"

namespace map_builder::core
{
namespace detail
{
KeyAxis::KeyAxis(const octomap::OcTree& lattice, const GridSpec& spec, int axis, const char* caller)
{
  const int count = axis == 0 ? spec.nx() : axis == 1 ? spec.ny() : spec.nz();
  keys_.resize(std::size_t(std::max(count, 0)));
  for (int c = 0; c < count; ++c)
  {
    const double value = cellCenter(spec, axis == 0 ? c : 0, axis == 1 ? c : 0, axis == 2 ? c : 0)[axis];
    octomap::key_type key;
    if (!lattice.coordToKeyChecked(value, key))
    {
      std::ostringstream msg;
      msg.precision(17);
      msg << caller << ": cell centre "
          << "xyz"[axis] << " = " << value << " m (cell " << c << ") lies outside OctoMap's key range for resolution "
          << lattice.getResolution() << " m";
      throw GridSpecError(msg.str());
    }
    keys_[std::size_t(c)] = key;
  }
  if (keys_.empty())
    return;
  // Centres grow with the cell index, and so (floor of a product) do their keys.
  first_key_ = keys_.front();
  const int last_key = keys_.back();
  cell_begin_.resize(std::size_t(last_key - first_key_ + 2));
  int cell = 0;
  for (int key = first_key_; key <= last_key + 1; ++key)
  {
    while (cell < count && keys_[std::size_t(cell)] < key)
      ++cell;
    cell_begin_[std::size_t(key - first_key_)] = cell;
  }
  // A shared key and a skipped one can balance out, so every key is checked.
  contiguous_ = true;
  for (int c = 0; c < count; ++c)
    contiguous_ = contiguous_ && keys_[std::size_t(c)] == first_key_ + c;
}

KeyLattice::KeyLattice(const GridSpec& spec, const char* caller)
{
  const octomap::OcTree lattice(spec.grid_size);
  for (int a = 0; a < 3; ++a)
    axis[a] = KeyAxis(lattice, spec, a, caller);
  resolution = lattice.getResolution();
  occupied_log = lattice.getClampingThresMaxLog();
  free_log = lattice.getClampingThresMinLog();
}

}  // namespace detail

bool isLatticeAligned(const GridSpec& spec)
{
  const double g = spec.grid_size;
  if (!(g > 0.0) || !std::isfinite(g))
  {
    return false;
  }
  for (const double origin : { spec.origin_x, spec.origin_y, spec.origin_z })
  {
    const double cells = origin / g;
    if (!std::isfinite(cells) || std::abs(cells - std::round(cells)) > 1e-9)
    {
      return false;
    }
  }
  return true;
}

}  // namespace map_builder::core
