#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <string>

namespace map_builder::core
{
/// Largest grid accepted unless configured otherwise (doc/contract.md section 7, `max_cells`).
constexpr std::uint64_t DEFAULT_MAX_CELLS = 500000000ULL;

/**
 * Largest grid built as one dense grid unless configured otherwise (`max_dense_cells`); larger
 * ones are built tile by tile. 2^28 cells: a dense grid keeps about 2 bytes a cell (the grid for
 * save_map and map_output, and the latched grid_3d), 512 MiB here, which with the markers and
 * OctoMaps of a fine grid stays within a 2 GB budget.
 */
constexpr std::uint64_t DEFAULT_MAX_DENSE_CELLS = std::uint64_t(1) << 28;

/**
 * Smallest and largest cell edge accepted [m]. A cell edge outside them is a unit or typing error
 * (a loaded model's coordinates reach at most +-1e9 m), and within them the numbers a grid gives
 * its users in float32 stay finite, non-zero and precise: the 2D map's resolution
 * (nav_msgs/MapMetaData, as map_server reads the YAML), where a grid_size of 1e300 becomes inf and
 * one of 1e-300 becomes 0, and the OctoMap's coordinates (octomap::point3d), which reach 32768 g.
 */
constexpr double MIN_GRID_SIZE_M = 1e-9;
constexpr double MAX_GRID_SIZE_M = 1e9;

/**
 * The eight SetGrid values of doc/contract.md section 1.
 *
 * Cell (i, j, k), 0 <= i < nx, 0 <= j < ny, 0 <= k < nz(), is the closed box
 *   [ox + i*g, ox + (i+1)*g] x [oy + j*g, oy + (j+1)*g] x [oz + (k-LO)*g, oz + (k-LO+1)*g]
 * in metres, model frame. Every bound is computed by cellLowerX/Y/Z() below, so two neighbouring
 * cells share the same double on their common face.
 */
struct GridSpec
{
  double origin_x = 0.0;              ///< outer corner of cell (0, 0, LO) in x [m]
  double origin_y = 0.0;              ///< outer corner of cell (0, 0, LO) in y [m]
  double origin_z = 0.0;              ///< the plane between layer LO-1 and layer LO [m]
  double grid_size = 0.0;             ///< cell edge g [m]
  std::int16_t grid_number_x = 0;     ///< NX
  std::int16_t grid_number_y = 0;     ///< NY
  std::int16_t grid_number_z_hi = 0;  ///< HI: layers above origin_z
  std::int16_t grid_number_z_lo = 0;  ///< LO: layers below origin_z

  int nx() const { return grid_number_x; }
  int ny() const { return grid_number_y; }
  /// NZ = HI + LO.
  int nz() const { return int(grid_number_z_hi) + int(grid_number_z_lo); }
  /// NX * NY * NZ (0 for specs with negative counts; validate() refuses those).
  std::uint64_t cellCount() const;
  /// NX * NY, the size of one z layer and of the 2D map.
  std::uint64_t layerCellCount() const;

  /// Exact equality of all eight values (as the archive reuse rule needs; NaN never equals).
  bool operator==(const GridSpec& other) const;
  bool operator!=(const GridSpec& other) const { return !(*this == other); }

  /// "origin (ox, oy, oz) size g cells NX x NY x (HI above + LO below)" with full precision.
  std::string toString() const;

  /// The name of the first of the eight fields that differs from `other` ("origin_x", ...), or "".
  std::string firstDifference(const GridSpec& other) const;

  /**
   * Checks doc/contract.md section 1: finite doubles, g > 0 within [MIN_GRID_SIZE_M, MAX_GRID_SIZE_M], NX >= 1, NY >=
   * 1, HI >= 0, LO >= 0, NZ >= 1, cellCount() <= max_cells, every cell centre inside OctoMap's key range (|c| < 32768
   * g).
   * @throws GridSpecError naming the field, its value and the reason.
   */
  void validate(std::uint64_t max_cells = DEFAULT_MAX_CELLS) const;
};

/**
 * Why `grid_size` is no cell edge a grid may have: "must be a finite number", "must be greater
 * than 0", or outside [MIN_GRID_SIZE_M, MAX_GRID_SIZE_M]; "" when it is one. GridSpec::validate()
 * and GridFitRequest::validate() both ask it.
 */
std::string gridSizeFault(double grid_size);

/// Linear index i + NX*(j + NY*k) of doc/contract.md section 1 (x fastest, then y, then z).
inline std::size_t cellIndex(const GridSpec& spec, int i, int j, int k)
{
  return std::size_t(i) + std::size_t(spec.nx()) * (std::size_t(j) + std::size_t(spec.ny()) * std::size_t(k));
}

/// Lower x bound ox + i*g of cell column i; cell i spans [cellLowerX(i), cellLowerX(i+1)].
inline double cellLowerX(const GridSpec& spec, int i)
{
  return spec.origin_x + double(i) * spec.grid_size;
}
/// Lower y bound oy + j*g of cell row j.
inline double cellLowerY(const GridSpec& spec, int j)
{
  return spec.origin_y + double(j) * spec.grid_size;
}
/// Lower z bound oz + (k-LO)*g of layer k (k = 0 is the lowest layer).
inline double cellLowerZ(const GridSpec& spec, int k)
{
  return spec.origin_z + double(k - int(spec.grid_number_z_lo)) * spec.grid_size;
}

/// Centre of cell (i, j, k) [m].
Eigen::Vector3d cellCenter(const GridSpec& spec, int i, int j, int k);

/// Lower corner of the whole grid (cell (0,0,0)'s minimum) [m].
Eigen::Vector3d gridMin(const GridSpec& spec);
/// Upper corner of the whole grid [m].
Eigen::Vector3d gridMax(const GridSpec& spec);

/**
 * Integer cell coordinate of a point along one axis: floor((p - lower) / g). A point exactly on
 * the border between cells c-1 and c maps to c (the border belongs to both closed boxes; this
 * picks the upper one). The result may lie outside [0, N); callers clamp.
 */
int floorCell(double p, double lower, double grid_size);

}  // namespace map_builder::core