// map_builder_cli end to end: runs the built binary (found next to this test binary) on a box
// written here, whose cells are worked out by hand, and on bad command lines.

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "test_helpers.h"

namespace
{
namespace fs = std::filesystem;
using map_builder::core::test::readBytes;

std::string shellQuote(const std::string& text)
{
  std::string quoted = "'";
  for (char c : text)
    quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

struct CliRun
{
  int status = -1;
  std::string out, err;
};

// The box [-0.4, 0.6] x [-0.2, 0.3] x [0.1, 0.6] as 12 outward-facing triangles. No face lies on
// a plane of the test grid (origin (-1, -1, 0), g = 0.5), so the closed-box rule needs no tie-break.
const char* const BOX_OBJ =
    "v -0.4 -0.2 0.1\nv 0.6 -0.2 0.1\nv 0.6 0.3 0.1\nv -0.4 0.3 0.1\n"
    "v -0.4 -0.2 0.6\nv 0.6 -0.2 0.6\nv 0.6 0.3 0.6\nv -0.4 0.3 0.6\n"
    "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";

// Grid: NX = 6 (x cells [-1 + 0.5 i, -0.5 + 0.5 i]), NY = 4, HI = 2, LO = 1 (z layers [-0.5, 0],
// [0, 0.5], [0.5, 1]). The box spans x cells 1..3, y cells 1..2, z layers 1..2; each of those 12
// cells contains a face (every cell row in y holds one of the faces y = -0.2, y = 0.3), so all 12
// are occupied and the 2D map has the 6 cells i = 1..3, j = 1..2.
const std::vector<std::string> GRID = { "--grid", "-1", "-1", "0", "0.5", "6", "4", "2", "1" };

bool boxCell(int i, int j, int k)
{
  return i >= 1 && i <= 3 && j >= 1 && j <= 2 && k >= 1 && k <= 2;
}

class Cli : public ::testing::Test
{
protected:
  void SetUp() override
  {
    cli_ = (fs::read_symlink("/proc/self/exe").parent_path() / "map_builder_cli").string();
    if (!fs::exists(cli_))
      GTEST_SKIP() << "map_builder_cli not built next to the test binary (" << cli_ << ")";
    model_ = dir_ + "/box.obj";
    std::ofstream(model_) << BOX_OBJ;
  }

  /// Runs the CLI with `args`; `environment` (e.g. "env -i VAR=value") goes before it.
  CliRun run(const std::vector<std::string>& args, const std::string& environment = "") const
  {
    std::string command = "cd " + shellQuote(dir_) + " && " + environment + " " + shellQuote(cli_);
    for (const std::string& arg : args)
      command += " " + shellQuote(arg);
    command += " > " + shellQuote(dir_ + "/stdout") + " 2> " + shellQuote(dir_ + "/stderr") + " < /dev/null";
    CliRun result;
    const int status = std::system(command.c_str());
    result.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    result.out = readBytes(dir_ + "/stdout");
    result.err = readBytes(dir_ + "/stderr");
    return result;
  }

  /// The box, its grid and `out` as --out.
  std::vector<std::string> argsWithOut(const std::string& out) const
  {
    std::vector<std::string> args = { "--model", model_ };
    args.insert(args.end(), GRID.begin(), GRID.end());
    args.insert(args.end(), { "--out", out });
    return args;
  }

  std::vector<std::string> boxArgs(std::initializer_list<std::string> extra = {}) const
  {
    std::vector<std::string> args = { "--model", model_ };
    args.insert(args.end(), GRID.begin(), GRID.end());
    args.insert(args.end(), { "--out", dir_ + "/maps" });
    args.insert(args.end(), extra);
    return args;
  }

  const map_builder::core::test::TempDir temp_{ "map_builder_cli_test" };
  const std::string dir_ = temp_.path();
  std::string cli_, model_;
};

/// The 2D map in the PGM written for the 6 x 4 grid: true where occupied, index i + 6 j.
std::vector<bool> pgmMap(const std::string& path)
{
  const std::string bytes = readBytes(path);
  const std::string header = "P5\n# CREATOR: map_builder 0.500000 m/pix\n6 4\n255\n";
  EXPECT_EQ(bytes.substr(0, header.size()), header);
  EXPECT_EQ(bytes.size(), header.size() + 24);
  std::vector<bool> map(24, false);
  for (int row = 0; row < 4; ++row)
    for (int i = 0; i < 6; ++i)
    {
      const unsigned char pixel = static_cast<unsigned char>(bytes[header.size() + std::size_t(row * 6 + i)]);
      EXPECT_TRUE(pixel == 0 || pixel == 254) << int(pixel);
      map[std::size_t(i + 6 * (3 - row))] = pixel == 0;  // image row 0 is the top, j = 3
    }
  return map;
}

TEST_F(Cli, GridsOverMaxDenseCellsAreBuiltInTiles)
{
  // The 6 x 4 x 3 box grid (72 cells) over max_dense_cells = 47: the same files but the .binvox.
  const CliRun dense = run(boxArgs({ "--basename", "dense" }));
  ASSERT_EQ(dense.status, 0) << dense.err;
  const CliRun tiled = run(boxArgs({ "--basename", "tiled", "--max-dense-cells", "47" }));
  ASSERT_EQ(tiled.status, 0) << tiled.err;
  EXPECT_NE(tiled.out.find("no .binvox: the grid was built tile by tile"), std::string::npos) << tiled.out;
  EXPECT_NE(tiled.out.find("occupied  3D 12 of 72 cells, 2D 6 of 24 cells"), std::string::npos) << tiled.out;
  EXPECT_TRUE(fs::exists(dir_ + "/maps/dense.binvox"));
  EXPECT_FALSE(fs::exists(dir_ + "/maps/tiled.binvox"));
  for (const std::string extension : { ".pgm", ".bt", ".ot", ".png" })
    EXPECT_EQ(readBytes(dir_ + "/maps/tiled" + extension), readBytes(dir_ + "/maps/dense" + extension)) << extension;
  const std::vector<bool> map = pgmMap(dir_ + "/maps/tiled.pgm");
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 6; ++i)
      EXPECT_EQ(map[std::size_t(i + 6 * j)], boxCell(i, j, 1) || boxCell(i, j, 2)) << i << " " << j;
}

TEST_F(Cli, ASaveReplacesTheWholeSetOrNothing)
{
  // A tiled build over a dense one's files: the earlier .binvox is no part of the new set and goes.
  ASSERT_EQ(run(boxArgs()).status, 0);
  const CliRun tiled = run(boxArgs({ "--max-dense-cells", "47" }));
  ASSERT_EQ(tiled.status, 0) << tiled.err;
  const auto listing = [&]
  {
    std::map<std::string, std::string> files;
    for (const auto& entry : fs::directory_iterator(dir_ + "/maps"))
      files[entry.path().filename().string()] = entry.is_directory() ? "<dir>" : readBytes(entry.path().string());
    return files;
  };
  std::map<std::string, std::string> before = listing();
  std::vector<std::string> names;
  for (const auto& file : before)
    names.push_back(file.first);
  EXPECT_EQ(names, (std::vector<std::string>{ "box.bt", "box.ot", "box.pgm", "box.png", "box.yaml" }));

  // A directory where the dense build's .binvox goes: refused, naming it, and the tiled set stays.
  fs::create_directory(dir_ + "/maps/box.binvox");
  before["box.binvox"] = "<dir>";
  const CliRun refused = run(boxArgs());
  EXPECT_EQ(refused.status, 1);
  EXPECT_EQ(refused.err, "map_builder_cli: cannot write " + dir_ + "/maps/box.binvox: it is a directory\n");
  EXPECT_EQ(listing(), before);
}

TEST_F(Cli, HelpExitsZero)
{
  const CliRun r = run({ "--help" });
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("--grid OX OY OZ G NX NY HI LO"), std::string::npos) << r.out;
  EXPECT_EQ(r.err, "");
}

TEST_F(Cli, BuildsTheBoxMaps)
{
  const CliRun r = run(boxArgs());
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.err, "");  // no progress bar: stderr is not a terminal, and the grid is on the lattice
  EXPECT_NE(r.out.find("3D 12 of 72 cells, 2D 6 of 24 cells"), std::string::npos) << r.out;
  for (const char* extension : { ".pgm", ".yaml", ".bt", ".ot", ".binvox", ".png" })
  {
    EXPECT_TRUE(fs::is_regular_file(dir_ + "/maps/box" + extension)) << extension;
    EXPECT_NE(r.out.find(dir_ + "/maps/box" + extension), std::string::npos) << extension;
  }

  const std::vector<bool> map = pgmMap(dir_ + "/maps/box.pgm");
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 6; ++i)
      EXPECT_EQ(map[std::size_t(i + 6 * j)], i >= 1 && i <= 3 && j >= 1 && j <= 2) << "cell " << i << ", " << j;
  EXPECT_NE(readBytes(dir_ + "/maps/box.yaml").find("image: box.pgm\nresolution: 0.5\norigin: [-1, -1, 0.0]\n"),
            std::string::npos);

  // The whole 3D grid through the binvox file: D = 6, index x*36 + z*6 + y.
  const std::string binvox = readBytes(dir_ + "/maps/box.binvox");
  const std::string header = "#binvox 1\ndim 6 6 6\ntranslate -1 -1 -0.5\nscale 3\ndata\n";
  ASSERT_EQ(binvox.substr(0, header.size()), header);
  std::set<std::array<int, 3>> occupied, expected;
  std::size_t index = 0;
  for (std::size_t pos = header.size(); pos + 1 < binvox.size(); pos += 2)
    for (int n = 0; n < static_cast<unsigned char>(binvox[pos + 1]); ++n, ++index)
      if (binvox[pos])
        occupied.insert({ int(index / 36), int(index % 6), int(index / 6 % 6) });
  EXPECT_EQ(index, 216u);
  for (int k = 0; k < 3; ++k)
    for (int j = 0; j < 4; ++j)
      for (int i = 0; i < 6; ++i)
        if (boxCell(i, j, k))
          expected.insert({ i, j, k });
  EXPECT_EQ(occupied, expected);
}

TEST_F(Cli, BasenameAndQuiet)
{
  const CliRun r = run(boxArgs({ "--basename", "lab", "--quiet" }));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_EQ(r.out, "");
  EXPECT_EQ(r.err, "");
  EXPECT_TRUE(fs::is_regular_file(dir_ + "/maps/lab.pgm"));
  EXPECT_FALSE(fs::exists(dir_ + "/maps/box.pgm"));
}

TEST_F(Cli, ProjectionOptionsReachTheBuild)
{
  // The prism [oz + 0.5, oz + 1] still meets the box (top z = 0.6): the same 6 cells.
  CliRun r = run(boxArgs({ "--ground-clearance", "0.5" }));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("2D 6 of 24 cells"), std::string::npos) << r.out;
  // The prism [oz, oz + 0.05] lies under the box (bottom z = 0.1): nothing is occupied.
  r = run(boxArgs({ "--projection-max-height", "0.05" }));
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("3D 12 of 72 cells, 2D 0 of 24 cells"), std::string::npos) << r.out;
  EXPECT_EQ(pgmMap(dir_ + "/maps/box.pgm"), std::vector<bool>(24, false));
}

TEST_F(Cli, FitsTheGridToTheModel)
{
  // The box [-0.4, 0.6] x [-0.2, 0.3] x [0.1, 0.6] at 0.5 m: x from -0.5 (3 cells to 1.0), y from
  // -0.5 (2 cells to 0.5), z from 0 (no ground plane, so origin_z is the bottom; 2 layers to 1.0).
  CliRun r = run({ "--model", model_, "--fit", "0.5", "--out", dir_ + "/fitted" });
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("(--grid -0.5 -0.5 0 0.5 3 2 2 0)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("3D 12 of 12 cells, 2D 6 of 6 cells"), std::string::npos) << r.out;
  // The printed --grid builds the very same files.
  r = run({ "--model", model_, "--grid", "-0.5", "-0.5", "0", "0.5", "3", "2", "2", "0", "--out", dir_ + "/given" });
  ASSERT_EQ(r.status, 0) << r.err;
  for (const char* extension : { ".pgm", ".yaml", ".bt", ".ot", ".binvox", ".png" })
    EXPECT_EQ(readBytes(dir_ + "/fitted/box" + extension), readBytes(dir_ + "/given/box" + extension)) << extension;

  // A margin of 0.5: x [-0.9, 1.1] -> -1 and 5 cells, y [-0.7, 0.8] -> -1 and 4; z [-0.4, 1.1] has 0
  // inside, the floor, which leaves the 2D map at origin_z 0.5: 2 layers below (-0.5), 2 above (1.5).
  r = run({ "--model", model_, "--fit", "0.5", "--margin", "0.5", "--out", dir_ + "/fitted" });
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("(--grid -1 -1 0.5 0.5 5 4 2 2)"), std::string::npos) << r.out;
  // A z range of [0, 0.5]: one layer.
  r = run({ "--model", model_, "--fit", "0.5", "--z-range", "0", "0.5", "--out", dir_ + "/fitted" });
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("(--grid -0.5 -0.5 0 0.5 3 2 1 0)"), std::string::npos) << r.out;
  r = run({ "--model", model_, "--fit", "0.5", "--origin-z", "0.5", "--out", dir_ + "/fitted" });
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("(--grid -0.5 -0.5 0.5 0.5 3 2 1 1)"), std::string::npos) << r.out;
}

struct BadInput
{
  std::vector<std::string> args;
  int status;
  std::vector<std::string> named;  // what the one-line message must name
};

TEST_F(Cli, RejectsBadInputWithAMessageNamingIt)
{
  const std::string plain_file = dir_ + "/plain";
  std::ofstream(plain_file) << "x";
  auto with = [&](std::vector<std::string> base, std::initializer_list<std::string> extra)
  {
    base.insert(base.end(), extra);
    return base;
  };
  // --model FILE, the box grid, then `rest`.
  auto modelArgs = [&](const std::string& model, std::initializer_list<std::string> rest)
  {
    std::vector<std::string> args = { "--model", model };
    args.insert(args.end(), GRID.begin(), GRID.end());
    args.insert(args.end(), rest);
    return args;
  };
  auto grid = [&](std::initializer_list<std::string> values)
  {
    std::vector<std::string> args = { "--model", model_, "--grid" };
    args.insert(args.end(), values);
    args.insert(args.end(), { "--out", dir_ + "/maps" });
    return args;
  };
  const std::vector<BadInput> cases = {
    { with(boxArgs(), { "--frobnicate" }), 2, { "--frobnicate" } },
    { { "--model" }, 2, { "--model" } },
    { { "--model", model_, "--out", dir_ + "/maps" }, 2, { "--grid" } },
    { modelArgs(model_, {}), 2, { "--out" } },
    { grid({ "-1", "-1", "0", "abc", "6", "4", "2", "1" }), 2, { "grid_size", "abc" } },
    { grid({ "-1", "-1", "0", "0.5", "6", "4" }), 2, { "--grid", "8 values" } },
    { grid({ "-1", "-1", "0", "-0.5", "6", "4", "2", "1" }), 2, { "grid_size", "-0.5" } },
    { grid({ "-1", "-1", "0", "0.5", "40000", "4", "2", "1" }), 2, { "grid_number_x", "40000" } },
    { grid({ "-1", "-1", "0", "0.5", "6", "0", "2", "1" }), 2, { "grid_number_y", "0" } },
    { grid({ "nan", "-1", "0", "0.5", "6", "4", "2", "1" }), 2, { "origin_x", "nan" } },
    // A number of 2000 digits is quoted by its first 128 and its size.
    { grid({ std::string(2000, '9'), "-1", "0", "0.5", "6", "4", "2", "1" }),
      2,
      { "origin_x: '" + std::string(128, '9') + "... (2000 bytes)' is not a finite number" } },
    { grid({ "-1", "-1", "0", "1e300", "6", "4", "2", "1" }),
      2,
      { "grid_size = 1.0000000000000001e+300", "1e-9 to 1e9" } },
    { { "--model", model_, "--fit", "1e300", "--out", dir_ + "/maps" }, 2, { "cannot fit a grid: grid_size", "1e-9" } },
    { with(boxArgs(), { "--threads", "x" }), 2, { "--threads", "x" } },
    { with(boxArgs(), { "--ground-clearance", "-1" }), 2, { "ground_clearance", "-1" } },
    { with(boxArgs(), { "--model-scale", "0" }), 2, { "model_scale", "0" } },
    { with(boxArgs(), { "--model-pose", "0", "0", "0", "0", "pi", "0" }), 2, { "pitch", "pi" } },
    { with(boxArgs(), { "--max-cells", "71" }), 2, { "max_cells", "71" } },
    { with(boxArgs(), { "--max-dense-cells", "0" }), 2, { "--max-dense-cells", "0" } },
    { with(boxArgs(), { "--load-cache-max-mb", "0" }), 2, { "--load-cache-max-mb", "0" } },
    { with(boxArgs(), { "--load-cache-dir" }), 2, { "--load-cache-dir", "a directory" } },
    { with(boxArgs(), { "--max-dense-cells", "47", "--fill-interior" }),
      2,
      { "max_dense_cells = 47", "fill_interior" } },
    { with(boxArgs(), { "--basename", ".." }), 2, { "basename", "\"..\"" } },
    { with(boxArgs(), { "--basename", "a/b" }), 2, { "basename", "a/b" } },
    { with(boxArgs(), { "--quiet", "--quiet" }), 2, { "--quiet" } },
    { with(boxArgs(), { "--fit", "0.5" }), 2, { "--grid", "--fit", "not both" } },
    { with(boxArgs(), { "--margin", "0.5" }), 2, { "--margin", "--fit" } },
    { { "--model", model_, "--fit", "0", "--out", dir_ + "/maps" }, 2, { "grid_size = 0" } },
    { { "--model", model_, "--fit", "0.5", "--z-range", "1", "--out", dir_ + "/maps" },
      2,
      { "--z-range", "2 values" } },
    { { "--model", model_, "--fit", "0.5", "--origin-z", "0.2", "--out", dir_ + "/maps" },
      2,
      { "origin_z = 0.2", "not a multiple of grid_size 0.5" } },
    // assimp reads OBJ coordinates as float: x [-0.4f, 0.6f] is [-0.40000000596, 0.60000002384].
    // 1/16 m: x from -0.4375 (17 columns), y from -0.25 (9 rows), z from 0.0625 (9 layers). At
    // 0.1 m the float bounds lie just outside the lattice (12 x 7 x 6); from g = 0.6f / 6 =
    // 0.1000000040 on, 10 x 5 x 6 = 300 cells (4 g, 2 g, 0 below; 6 g, 3 g, 6 g above), so 0.101.
    { { "--model", model_, "--fit", "0.0625", "--max-cells", "300", "--out", dir_ + "/maps" },
      2,
      { "17 x 9 x 9 = 1377 cells", "max_cells = 300",
        "the finest grid_size that fits is 0.101 (10 x 5 x 6 = 300 cells)" } },
    { { "--model", model_, "--fit", "0.1", "--max-cells", "300", "--out", dir_ + "/maps" },
      2,
      { "12 x 7 x 6 = 504 cells" } },
    { modelArgs(dir_ + "/missing.obj", { "--out", dir_ + "/maps" }), 1, { dir_ + "/missing.obj" } },
    { modelArgs(std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/garbage.stl", { "--out", dir_ + "/maps" }),
      1,
      { "garbage.stl" } },
  };
  for (const BadInput& c : cases)
  {
    std::string shown;
    for (const std::string& arg : c.args)
      shown += " " + arg;
    const CliRun r = run(c.args);
    EXPECT_EQ(r.status, c.status) << shown << "\n" << r.err;
    const std::string first_line = r.err.substr(0, r.err.find('\n'));
    EXPECT_EQ(first_line.rfind("map_builder_cli: ", 0), 0u) << shown << "\n" << r.err;
    for (const std::string& name : c.named)
      EXPECT_NE(first_line.find(name), std::string::npos) << shown << ": message does not name " << name << "\n"
                                                          << r.err;
    EXPECT_EQ(r.out, "") << shown;
    EXPECT_FALSE(fs::exists(dir_ + "/maps/box.pgm")) << shown;
  }

  // An output directory under a regular file: a build error naming the directory, nothing written.
  const CliRun r = run(modelArgs(model_, { "--out", plain_file + "/maps" }));
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_NE(r.err.find("output directory " + plain_file + "/maps"), std::string::npos) << r.err;
  EXPECT_EQ(readBytes(plain_file), "x");
}

TEST_F(Cli, ADanglingOutLinkIsNamedWithItsTarget)
{
  // create_directories() (like mkdir -p) does not make the missing folder a link points to, and said "File exists".
  const std::string link = dir_ + "/maps_link", target = dir_ + "/nowhere/maps";
  fs::create_symlink(target, link);
  const CliRun r = run(argsWithOut(link));
  EXPECT_EQ(r.status, 1) << r.err;
  EXPECT_EQ(r.err, "map_builder_cli: cannot create output directory " + link + ": " + link + " is a symbolic link to " +
                       target + ", which does not exist; create that folder (or give the folder itself as --out)\n");
  EXPECT_FALSE(fs::exists(target));
  // Under a dangling link too.
  const CliRun below = run(argsWithOut(link + "/sub"));
  EXPECT_NE(below.err.find(link + " is a symbolic link to " + target + ", which does not exist"), std::string::npos)
      << below.err;
  // A link to a folder that exists is followed.
  fs::create_directories(target);
  const CliRun followed = run(argsWithOut(link));
  EXPECT_EQ(followed.status, 0) << followed.err;
  EXPECT_TRUE(fs::exists(target + "/box.pgm"));
}

TEST_F(Cli, ASubnormalNumberIsReadAsTheNearestDouble)
{
  // 4e-320 is below the smallest normal double: strtod says ERANGE, but it is finite, as Python and YAML read it.
  const CliRun r = run(boxArgs({ "--model-pose", "4e-320", "0", "0", "0", "0", "-4e-320" }));
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("occupied  3D 12 of 72 cells, 2D 6 of 24 cells"), std::string::npos) << r.out;
  const CliRun overflow = run(boxArgs({ "--model-pose", "1e309", "0", "0", "0", "0", "0" }));
  EXPECT_EQ(overflow.status, 2);
  EXPECT_NE(overflow.err.find("'1e309' is not a finite number"), std::string::npos) << overflow.err;
}

TEST_F(Cli, GazeboWorldFromAPlainShellCountsListsOrRefusesItsWarnings)
{
  // Only ROS_PACKAGE_PATH is set (the folder holding the fixture world package) and HOME is
  // empty: worlds/wrong_case.world is found as gzserver finds it, through the package's
  // gazebo_media_path export; its statue mesh is named in the wrong letter case.
  const map_builder::core::test::TempDir home("map_builder_cli_home");
  const std::string plain = "env -i PATH=/usr/bin:/bin HOME=" + shellQuote(home.path()) + " ROS_PACKAGE_PATH=" +
                            shellQuote(std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/gazebo");
  // Grid: x cells [-2.47 + 0.5 i, ...] for i < 10, y cells [-0.97 + 0.5 j, ...] for j < 4, z [0.01, 1.01].
  const std::vector<std::string> args = {
    "--model", "worlds/wrong_case.world", "--grid", "-2.47", "-0.97", "0.01", "0.5", "10", "4", "2", "0",
    "--out",   dir_ + "/gazebo"
  };
  CliRun counted = run(args, plain);
  ASSERT_EQ(counted.status, 0) << counted.err;
  // The crate [1.5, 2.5] x [-0.5, 0.5] x [0, 1] occupies columns 7..9 and rows 0..2: 9 cells. The
  // statue ([-2.25, -1.75] x [-0.25, 0.25], columns 0..1, rows 1..2) is left out, as in Gazebo.
  EXPECT_NE(counted.out.find("2D 9 of 40 cells"), std::string::npos) << counted.out;
  EXPECT_NE(counted.out.find("warnings  1 (--verbose lists them)"), std::string::npos) << counted.out;
  EXPECT_NE(counted.err.find("map_builder_cli: warning: 1 load warning(s)"), std::string::npos) << counted.err;
  EXPECT_EQ(counted.err.find("Statue.OBJ"), std::string::npos) << counted.err;

  std::vector<std::string> verbose = args;
  verbose.push_back("--verbose");
  const CliRun listed = run(verbose, plain);
  ASSERT_EQ(listed.status, 0) << listed.err;
  EXPECT_NE(listed.err.find("model 'statue' link 'body' collision 'stone': mesh uri "
                            "'file://models/statue/meshes/Statue.OBJ' cannot be resolved"),
            std::string::npos)
      << listed.err;

  std::vector<std::string> strict = args;
  strict.push_back("--strict");
  const CliRun refused = run(strict, plain);
  EXPECT_EQ(refused.status, 1) << refused.err;
  EXPECT_NE(refused.err.find("refused: strict_world is set"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("Statue.OBJ"), std::string::npos) << refused.err;
}

TEST_F(Cli, SdformatFaultsGazeboToleratesAreCountedListedOrRefused)
{
  // invalid_inertia.world: one link whose inertia sdformat 12 refuses; its collision is the box
  // x [0, 2], y [1.5, 2.5], z [0, 0.5].
  const std::string world = std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/sdf/tolerance/invalid_inertia.world";
  // Grid: x cells [-0.27 + 0.5 i, ...] (i = 0..4 overlap [0, 2]), y cells [1.03 + 0.5 j, ...]
  // (j = 0..2 overlap [1.5, 2.5]), one z layer [0.01, 0.51] holding the top face: 15 of 24 cells.
  // Without the load cache, so that the --load-only below reads the world and shows its stages.
  const std::vector<std::string> grid = {
    "--model", world, "--grid", "-0.27",           "1.03",           "0.01", "0.5", "6", "4",
    "1",       "0",   "--out",  dir_ + "/inertia", "--no-load-cache"
  };
  const CliRun built = run(grid);
  ASSERT_EQ(built.status, 0) << built.err;
  EXPECT_NE(built.out.find("2D 15 of 24 cells"), std::string::npos) << built.out;
  EXPECT_NE(built.out.find("warnings  1 (--verbose lists them)"), std::string::npos) << built.out;
  EXPECT_NE(built.out.find("load      loaded in "), std::string::npos) << built.out;
  EXPECT_NE(built.err.find("map_builder_cli: warning: 1 load warning(s)"), std::string::npos) << built.err;

  const CliRun loaded = run({ "--load-only", "--model", world, "--verbose" });
  ASSERT_EQ(loaded.status, 0) << loaded.err;
  EXPECT_NE(loaded.out.find("warnings  1\n"), std::string::npos) << loaded.out;
  EXPECT_NE(loaded.out.find("parse "), std::string::npos) << loaded.out;
  EXPECT_NE(loaded.err.find("map_builder_cli: warning: " + world +
                            ": line 13: model 'cart' link 'chassis': A link named chassis has invalid inertia"),
            std::string::npos)
      << loaded.err;

  const CliRun refused = run({ "--load-only", "--model", world, "--strict" });
  EXPECT_EQ(refused.status, 1) << refused.err;
  EXPECT_NE(refused.err.find("invalid inertia"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("refused: strict_world is set"), std::string::npos) << refused.err;
  EXPECT_EQ(refused.out, "");

  const CliRun misused = run({ "--load-only", "--model", world, "--out", dir_ + "/x" });
  EXPECT_EQ(misused.status, 2) << misused.err;
  EXPECT_NE(misused.err.find("--load-only"), std::string::npos) << misused.err;
}

TEST_F(Cli, LoadsThroughTheLoadCacheUnlessTurnedOff)
{
  const std::string cache = dir_ + "/cache";
  const std::vector<std::string> load = { "--load-only", "--model", model_, "--load-cache-dir", cache };
  const CliRun first = run(load);
  ASSERT_EQ(first.status, 0) << first.err;
  EXPECT_NE(first.out.find("parse "), std::string::npos) << first.out;
  EXPECT_NE(first.out.find(", cache "), std::string::npos) << first.out;
  EXPECT_NE(first.out.find("(miss: no entry; stored "), std::string::npos) << first.out;
  const CliRun second = run(load);
  ASSERT_EQ(second.status, 0) << second.err;
  EXPECT_NE(second.out.find(": cache "), std::string::npos) << second.out;
  EXPECT_NE(second.out.find("(hit: 1 file unchanged)"), std::string::npos) << second.out;
  EXPECT_EQ(second.out.substr(0, second.out.find('\n')), first.out.substr(0, first.out.find('\n')));

  // A build reads the model from the cache too, and its maps are those of an uncached load.
  const CliRun cached_build = run(boxArgs({ "--load-cache-dir", cache }));
  ASSERT_EQ(cached_build.status, 0) << cached_build.err;
  EXPECT_NE(cached_build.out.find("(hit: "), std::string::npos) << cached_build.out;
  const std::string cached_pgm = readBytes(dir_ + "/maps/box.pgm");
  const CliRun uncached_build = run(boxArgs({ "--no-load-cache" }));
  ASSERT_EQ(uncached_build.status, 0) << uncached_build.err;
  EXPECT_EQ(uncached_build.out.find("cache "), std::string::npos) << uncached_build.out;
  EXPECT_EQ(readBytes(dir_ + "/maps/box.pgm"), cached_pgm);

  // Off: nothing looked up, nothing kept, no folder made.
  const CliRun off = run({ "--load-only", "--model", model_, "--no-load-cache", "--load-cache-dir", dir_ + "/unused" });
  ASSERT_EQ(off.status, 0) << off.err;
  EXPECT_EQ(off.out.find("cache "), std::string::npos) << off.out;
  EXPECT_FALSE(fs::exists(dir_ + "/unused"));
}

}  // namespace
