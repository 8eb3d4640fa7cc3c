#pragma once
// Small builders shared by the tests: a grid from its eight values, a box as triangles, a temporary
// folder, a file's bytes, an OcTree's serialised bytes and the OcTrees doc/contract.md section 4 defines;
// where the optional OpenHRP3 sample models are.

#include <gtest/gtest.h>
#include <octomap/OcTree.h>
#include <stdlib.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <unordered_map>
#include <vector>

#include "map_builder/geometry/dense_grid.h"
#include "map_builder/geometry/grid_spec.h"
#include "map_builder/geometry/triangle_mesh.h"

namespace map_builder::core::test
{
/**
 * The folder of OpenHRP3's sample models, `<dir>/models/openhrp3`, which a checkout does not hold: `<dir>` is the
 * environment's MAP_BUILDER_SHARED_DIR when set, else the folder the build's MAP_BUILDER_SHARED_DIR names (beside
 * the checkout). The tests that read it skip when it is absent; test/data/openhrp/ checks the same behaviour.
 */
inline std::string openHrpModelsDir()
{
  const char* from_environment = std::getenv("MAP_BUILDER_SHARED_DIR");
  const std::string dir = from_environment && *from_environment ? from_environment : MAP_BUILDER_SHARED_DIR;
  return dir + "/models/openhrp3";
}

/// The eight SetGrid values in their order (no validation).
inline GridSpec makeSpec(double ox, double oy, double oz, double g, int nx, int ny, int hi, int lo)
{
  GridSpec spec;
  spec.origin_x = ox;
  spec.origin_y = oy;
  spec.origin_z = oz;
  spec.grid_size = g;
  spec.grid_number_x = std::int16_t(nx);
  spec.grid_number_y = std::int16_t(ny);
  spec.grid_number_z_hi = std::int16_t(hi);
  spec.grid_number_z_lo = std::int16_t(lo);
  return spec;
}

/// The 12 triangles of the box [lo, hi], moved by `pose`.
inline TriangleMesh boxMesh(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                            const Eigen::Affine3d& pose = Eigen::Affine3d::Identity())
{
  Eigen::Vector3d c[8];
  for (int n = 0; n < 8; ++n)
    c[n] = pose * Eigen::Vector3d(n & 1 ? hi.x() : lo.x(), n & 2 ? hi.y() : lo.y(), n & 4 ? hi.z() : lo.z());
  const int faces[6][4] = { { 0, 2, 3, 1 }, { 4, 5, 7, 6 }, { 0, 1, 5, 4 },
                            { 2, 6, 7, 3 }, { 0, 4, 6, 2 }, { 1, 3, 7, 5 } };
  TriangleMesh mesh;
  for (const auto& f : faces)
  {
    mesh.triangles.push_back({ c[f[0]], c[f[1]], c[f[2]] });
    mesh.triangles.push_back({ c[f[0]], c[f[2]], c[f[3]] });
  }
  return mesh;
}

/// A fresh folder in gtest's temporary directory, removed with everything in it at scope exit.
class TempDir
{
public:
  explicit TempDir(const std::string& prefix = "map_builder_test")
  {
    std::string name = ::testing::TempDir() + prefix + "_XXXXXX";
    if (!mkdtemp(&name[0]))
      throw std::runtime_error("mkdtemp failed for " + name);
    path_ = name;
  }
  ~TempDir()
  {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

private:
  std::string path_;
};

/// Sets an environment variable for one scope and restores it.
class ScopedEnv
{
public:
  ScopedEnv(const char* name, const std::string& value) : name_(name)
  {
    if (const char* old = std::getenv(name))
      old_ = std::string(old);
    setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv()
  {
    if (old_)
      setenv(name_, old_->c_str(), 1);
    else
      unsetenv(name_);
  }
  ScopedEnv(const ScopedEnv&) = delete;
  ScopedEnv& operator=(const ScopedEnv&) = delete;

private:
  const char* name_;
  std::optional<std::string> old_;
};

/// The whole content of the file at `path` (a failed expectation if it cannot be opened).
inline std::string readBytes(const std::string& path)
{
  std::ifstream in(path, std::ios::binary);
  EXPECT_TRUE(in.good()) << path;
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

/// What OcTree::writeBinaryData() (binary) or writeData() (full) writes for `tree`.
inline std::vector<std::int8_t> streamBytes(const octomap::OcTree& tree, bool binary)
{
  std::stringstream stream;
  EXPECT_TRUE(binary ? tree.writeBinaryData(stream) : tree.writeData(stream));
  const std::string bytes = stream.str();
  return std::vector<std::int8_t>(bytes.begin(), bytes.end());
}

/// The slow definition of doc/contract.md section 4: one lazy updateNode() per cell centre, then inner nodes,
/// then prune. Half a cell off the lattice two centres can share a leaf, which this does not OR
/// (the last cell's value is added to the first's): leafwiseTree() is the definition there.
inline std::unique_ptr<octomap::OcTree> updateNodeTree(const DenseGrid& grid)
{
  const GridSpec& spec = grid.spec();
  auto tree = std::make_unique<octomap::OcTree>(spec.grid_size);
  for (int k = 0; k < spec.nz(); ++k)
    for (int j = 0; j < spec.ny(); ++j)
      for (int i = 0; i < spec.nx(); ++i)
      {
        const Eigen::Vector3d c = cellCenter(spec, i, j, k);
        octomap::OcTreeKey key;
        EXPECT_TRUE(tree->coordToKeyChecked(c.x(), c.y(), c.z(), key));
        tree->updateNode(key, grid.occupied(i, j, k) ? tree->getClampingThresMaxLog() : tree->getClampingThresMinLog(),
                         true);
      }
  tree->updateInnerOccupancy();
  tree->prune();
  return tree;
}

/// The tree doc/contract.md section 4 describes for any grid, built independently of the conversion: each leaf
/// that coordToKey() gives a cell centre is occupied if any cell rounding to it is, else free; then
/// inner nodes and pruning. Off the half-cell shift this is updateNodeTree().
inline std::unique_ptr<octomap::OcTree> leafwiseTree(const DenseGrid& grid)
{
  const GridSpec& spec = grid.spec();
  auto tree = std::make_unique<octomap::OcTree>(spec.grid_size);
  std::unordered_map<octomap::OcTreeKey, bool, octomap::OcTreeKey::KeyHash> leaf_occupied;
  for (int k = 0; k < spec.nz(); ++k)
    for (int j = 0; j < spec.ny(); ++j)
      for (int i = 0; i < spec.nx(); ++i)
      {
        const Eigen::Vector3d c = cellCenter(spec, i, j, k);
        const octomap::OcTreeKey key = tree->coordToKey(c.x(), c.y(), c.z());
        leaf_occupied[key] = leaf_occupied[key] || grid.occupied(i, j, k);
      }
  for (const auto& leaf : leaf_occupied)
    tree->setNodeValue(leaf.first, leaf.second ? tree->getClampingThresMaxLog() : tree->getClampingThresMinLog(), true);
  tree->updateInnerOccupancy();
  tree->prune();
  return tree;
}

}  // namespace map_builder::core::test
