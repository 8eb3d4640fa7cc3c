// Map file writer tests. Each file is read back by an independent reader written here from the
// format's own rules (map_server's loader, the binvox spec, the PNG spec) or by the format's
// reference tool (octomap, binvox2bt), and compared with cells chosen by hand.

#include <gtest/gtest.h>
#include <octomap/AbstractOcTree.h>
#include <octomap/OcTree.h>
#include <zlib.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "map_builder/build/map_building.h"
#include "map_builder/io/map_files.h"
#include "map_builder/util/errors.h"
#include "test_helpers.h"

namespace map_builder::core
{
namespace
{
namespace fs = std::filesystem;

using test::makeSpec;
using test::readBytes;
using test::TempDir;

std::vector<std::string> directoryEntries(const std::string& path)
{
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(path))
    names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// The 7 x 4 test map, drawn with the highest y row first as the image shows it ('#' occupied).
const char* const MAP_ROWS[4] = {
  "#......",  // j = 3
  "..##...",  // j = 2
  "......#",  // j = 1
  "##...#.",  // j = 0
};

std::vector<std::uint8_t> testMap2d()
{
  std::vector<std::uint8_t> map(7 * 4, 0);
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 7; ++i)
      map[std::size_t(i + 7 * j)] = MAP_ROWS[3 - j][i] == '#' ? 1 : 0;
  return map;
}

// ------------------------------------------------------------------ map_server's reading rules

/// The YAML keys map_server reads, each as its raw text (one `key: value` per line).
std::map<std::string, std::string> readSimpleYaml(const std::string& path)
{
  std::map<std::string, std::string> keys;
  std::istringstream in(readBytes(path));
  std::string line;
  while (std::getline(in, line))
  {
    const std::size_t colon = line.find(": ");
    if (colon != std::string::npos)
      keys[line.substr(0, colon)] = line.substr(colon + 2);
  }
  return keys;
}

struct Pgm
{
  int width = 0, height = 0, max_value = 0;
  std::string pixels;
};

/// Reads a binary P5 PGM as map_server's SDL_image does: magic, then width, height and maxval
/// separated by whitespace with '#' comments, one whitespace byte, then the raster.
Pgm readPgm(const std::string& path)
{
  const std::string bytes = readBytes(path);
  Pgm pgm;
  EXPECT_EQ(bytes.substr(0, 2), "P5");
  std::size_t pos = 2;
  int* fields[3] = { &pgm.width, &pgm.height, &pgm.max_value };
  for (int* field : fields)
  {
    while (pos < bytes.size() && (std::isspace(static_cast<unsigned char>(bytes[pos])) || bytes[pos] == '#'))
    {
      if (bytes[pos] == '#')
        pos = bytes.find('\n', pos);
      ++pos;
    }
    std::size_t end = pos;
    while (end < bytes.size() && std::isdigit(static_cast<unsigned char>(bytes[end])))
      ++end;
    *field = std::atoi(bytes.substr(pos, end - pos).c_str());
    pos = end;
  }
  pgm.pixels = bytes.substr(pos + 1);
  return pgm;
}

/// map_server's loadMapFromFile with negate 0: 100 occupied, 0 free, -1 unknown, row-major from
/// the lowest y (image row 0 is the top).
std::vector<int> mapServerCells(const Pgm& pgm, double occupied_thresh, double free_thresh)
{
  std::vector<int> cells(std::size_t(pgm.width) * std::size_t(pgm.height), -2);
  for (int row = 0; row < pgm.height; ++row)
    for (int i = 0; i < pgm.width; ++i)
    {
      const int value = static_cast<unsigned char>(pgm.pixels[std::size_t(row * pgm.width + i)]);
      const double p = (255.0 - value) / 255.0;
      const int cell = p > occupied_thresh ? 100 : (p < free_thresh ? 0 : -1);
      cells[std::size_t(i + pgm.width * (pgm.height - row - 1))] = cell;
    }
  return cells;
}

TEST(MapFiles, MapServerPairReadsBackCellForCell)
{
  TempDir dir;
  const GridSpec spec = makeSpec(-3.25, 1.5, 0.4, 0.25, 7, 4, 2, 1);
  const std::vector<std::uint8_t> map = testMap2d();
  const std::vector<std::string> written = writeMapServerFiles(dir.file("office"), spec, map);
  ASSERT_EQ(written, (std::vector<std::string>{ dir.file("office.pgm"), dir.file("office.yaml") }));

  std::map<std::string, std::string> yaml = readSimpleYaml(dir.file("office.yaml"));
  EXPECT_EQ(yaml["image"], "office.pgm");  // relative to the YAML, as map_saver writes it
  EXPECT_EQ(std::stod(yaml["resolution"]), 0.25);
  EXPECT_EQ(yaml["origin"], "[-3.25, 1.5, 0.0]");
  EXPECT_EQ(yaml["negate"], "0");
  const double occupied_thresh = std::stod(yaml["occupied_thresh"]);
  const double free_thresh = std::stod(yaml["free_thresh"]);
  EXPECT_EQ(occupied_thresh, 0.65);
  EXPECT_EQ(free_thresh, 0.196);

  const Pgm pgm = readPgm(dir.path() + "/" + yaml["image"]);
  ASSERT_EQ(pgm.width, 7);
  ASSERT_EQ(pgm.height, 4);
  EXPECT_EQ(pgm.max_value, 255);
  ASSERT_EQ(pgm.pixels.size(), 28u);
  const std::vector<int> cells = mapServerCells(pgm, occupied_thresh, free_thresh);
  for (int j = 0; j < 4; ++j)
    for (int i = 0; i < 7; ++i)
      EXPECT_EQ(cells[std::size_t(i + 7 * j)], MAP_ROWS[3 - j][i] == '#' ? 100 : 0) << "cell " << i << ", " << j;
}

TEST(MapFiles, PgmByteLayout)
{
  TempDir dir;
  const GridSpec spec = makeSpec(-3.25, 1.5, 0.0, 0.25, 7, 4, 1, 0);
  writeMapServerFiles(dir.file("m"), spec, testMap2d());
  const std::string bytes = readBytes(dir.file("m.pgm"));
  const std::string header = "P5\n# CREATOR: map_builder 0.250000 m/pix\n7 4\n255\n";
  ASSERT_EQ(bytes.size(), header.size() + 28);
  EXPECT_EQ(bytes.substr(0, header.size()), header);
  // Row 0 of the raster is j = 3 ("#......"), the last row j = 0 ("##...#.").
  const std::string raster = bytes.substr(header.size());
  EXPECT_EQ(raster.substr(0, 7), std::string("\x00\xfe\xfe\xfe\xfe\xfe\xfe", 7));
  EXPECT_EQ(raster.substr(21, 7), std::string("\x00\x00\xfe\xfe\xfe\x00\xfe", 7));
  EXPECT_EQ(readBytes(dir.file("m.yaml")),
            "image: m.pgm\nresolution: 0.25\norigin: [-3.25, 1.5, 0.0]\nnegate: 0\noccupied_thresh: 0.65\n"
            "free_thresh: 0.196\n\n");
}

TEST(MapFiles, YamlQuotesImageNamesThatAreNotPlainScalars)
{
  TempDir dir;
  const GridSpec spec = makeSpec(0.0, 0.0, 0.0, 0.1, 7, 4, 1, 0);
  writeMapServerFiles(dir.file("floor: 2 \"west\""), spec, testMap2d());
  EXPECT_EQ(readSimpleYaml(dir.file("floor: 2 \"west\".yaml"))["image"], "\"floor: 2 \\\"west\\\".pgm\"");
}

TEST(MapFiles, MapServerFilesRejectWrongMapSize)
{
  TempDir dir;
  const GridSpec spec = makeSpec(0.0, 0.0, 0.0, 0.1, 7, 4, 1, 0);
  try
  {
    writeMapServerFiles(dir.file("m"), spec, std::vector<std::uint8_t>(27, 0));
    FAIL() << "no exception";
  }
  catch (const MapBuilderError& e)
  {
    EXPECT_NE(std::string(e.what()).find("m.pgm"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("27"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(directoryEntries(dir.path()).empty());
}

// ------------------------------------------------------------------ OctoMap files

using LeafSet = std::map<std::tuple<std::uint16_t, std::uint16_t, std::uint16_t, unsigned>, float>;

LeafSet leaves(const octomap::OcTree& tree)
{
  LeafSet set;
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it)
    set[std::make_tuple(it.getKey()[0], it.getKey()[1], it.getKey()[2], it.getDepth())] = it->getLogOdds();
  return set;
}

/// A small tree with occupied and free leaves at the clamping bounds and one pruned 2x2x2 block.
octomap::OcTree handTree()
{
  octomap::OcTree tree(0.25);
  const float hit = tree.getClampingThresMaxLog(), miss = tree.getClampingThresMinLog();
  tree.updateNode(octomap::point3d(-3.1f, 1.6f, 0.1f), hit);
  tree.updateNode(octomap::point3d(0.6f, -0.3f, 2.2f), hit);
  tree.updateNode(octomap::point3d(-1.9f, 0.4f, 0.1f), miss);
  for (int dx = 0; dx < 2; ++dx)
    for (int dy = 0; dy < 2; ++dy)
      for (int dz = 0; dz < 2; ++dz)
        tree.updateNode(octomap::point3d(0.125f + 0.25f * dx, 0.125f + 0.25f * dy, 0.125f + 0.25f * dz), miss);
  tree.updateInnerOccupancy();
  tree.prune();
  return tree;
}

TEST(MapFiles, OctomapBinaryFileReadsBackEqual)
{
  TempDir dir;
  const octomap::OcTree tree = handTree();
  const LeafSet expected = leaves(tree);
  ASSERT_EQ(expected.size(), 4u);  // 3 single leaves + the pruned block

  writeOctomapFile(dir.file("t.bt"), tree, true);
  octomap::OcTree read(0.1);
  ASSERT_TRUE(read.readBinary(dir.file("t.bt")));
  EXPECT_EQ(read.getResolution(), 0.25);
  const LeafSet got = leaves(read);
  ASSERT_EQ(got.size(), expected.size());
  for (const auto& [key, log_odds] : expected)
  {
    ASSERT_TRUE(got.count(key));
    // .bt keeps only free/occupied; the reader puts them at the clamping bounds again.
    EXPECT_EQ(got.at(key) > 0, log_odds > 0);
    EXPECT_FLOAT_EQ(got.at(key), log_odds);
  }
}

TEST(MapFiles, OctomapFullFileReadsBackEqual)
{
  TempDir dir;
  const octomap::OcTree tree = handTree();
  writeOctomapFile(dir.file("t.ot"), tree, false);
  std::unique_ptr<octomap::AbstractOcTree> abstract(octomap::AbstractOcTree::read(dir.file("t.ot")));
  ASSERT_TRUE(abstract);
  const auto* read = dynamic_cast<const octomap::OcTree*>(abstract.get());
  ASSERT_NE(read, nullptr) << abstract->getTreeType();
  EXPECT_EQ(read->getResolution(), 0.25);
  EXPECT_EQ(leaves(*read), leaves(tree));
}

TEST(MapFiles, OctomapFilesKeepTheExactResolution)
{
  TempDir dir;
  octomap::OcTree tree(0.123456789);
  tree.updateNode(octomap::point3d(1.0f, 2.0f, 3.0f), tree.getClampingThresMaxLog());
  writeOctomapFile(dir.file("r.bt"), tree, true);
  writeOctomapFile(dir.file("r.ot"), tree, false);
  octomap::OcTree binary(0.1);
  ASSERT_TRUE(binary.readBinary(dir.file("r.bt")));
  EXPECT_EQ(binary.getResolution(), 0.123456789);  // octomap's own writer would give 0.123457
  std::unique_ptr<octomap::AbstractOcTree> full(octomap::AbstractOcTree::read(dir.file("r.ot")));
  ASSERT_TRUE(full);
  EXPECT_EQ(full->getResolution(), 0.123456789);
  EXPECT_NE(readBytes(dir.file("r.bt")).find("\nres 0.123456789\ndata\n"), std::string::npos);
}

TEST(MapFiles, OctomapHeaderMatchesOctomapsOwnWriter)
{
  const octomap::OcTree tree = handTree();  // resolution 0.25: octomap's 6 digits are exact
  std::ostringstream expected_bt, expected_ot;
  ASSERT_TRUE(tree.writeBinaryConst(expected_bt));
  ASSERT_TRUE(tree.write(expected_ot));
  TempDir dir;
  writeOctomapFile(dir.file("t.bt"), tree, true);
  writeOctomapFile(dir.file("t.ot"), tree, false);
  EXPECT_EQ(readBytes(dir.file("t.bt")), expected_bt.str());
  EXPECT_EQ(readBytes(dir.file("t.ot")), expected_ot.str());
}

// ------------------------------------------------------------------ binvox

/// The 5 x 3 x 4 test grid: origin (-0.75, 0.5, 0.25), g = 0.25, LO = 1 so z starts at 0.
DenseGrid binvoxTestGrid()
{
  DenseGrid grid(makeSpec(-0.75, 0.5, 0.25, 0.25, 5, 3, 3, 1));
  for (auto [i, j, k] : { std::array<int, 3>{ 0, 0, 0 }, { 4, 0, 0 }, { 1, 2, 3 }, { 3, 1, 2 }, { 4, 2, 3 } })
    grid.set(i, j, k, 1);
  return grid;
}

/// The occupied cells' centres by hand: (-0.75 + (i+0.5)/4, 0.5 + (j+0.5)/4, (k+0.5)/4).
const std::set<std::array<double, 3>> BINVOX_CENTRES = {
  { -0.625, 0.625, 0.125 }, { 0.375, 0.625, 0.125 }, { -0.375, 1.125, 0.875 },
  { 0.125, 0.875, 0.625 },  { 0.375, 1.125, 0.875 },
};

TEST(MapFiles, BinvoxHeaderAndVoxelOrder)
{
  TempDir dir;
  writeBinvox(dir.file("g.binvox"), binvoxTestGrid());
  const std::string bytes = readBytes(dir.file("g.binvox"));
  const std::string header = "#binvox 1\ndim 5 5 5\ntranslate -0.75 0.5 0\nscale 1.25\ndata\n";
  ASSERT_EQ(bytes.substr(0, header.size()), header);

  // Decode by the spec: (value, count) pairs, index = x * d*d + z * d + y.
  std::set<std::array<int, 3>> voxels;
  std::size_t index = 0;
  for (std::size_t pos = header.size(); pos + 1 < bytes.size(); pos += 2)
  {
    const unsigned value = static_cast<unsigned char>(bytes[pos]);
    const unsigned count = static_cast<unsigned char>(bytes[pos + 1]);
    ASSERT_LE(value, 1u);
    ASSERT_GE(count, 1u);
    for (unsigned n = 0; n < count; ++n, ++index)
      if (value)
        voxels.insert({ int(index / 25), int(index % 5), int(index / 5 % 5) });
  }
  EXPECT_EQ((bytes.size() - header.size()) % 2, 0u);
  EXPECT_EQ(index, 125u);
  EXPECT_EQ(voxels, (std::set<std::array<int, 3>>{ { 0, 0, 0 }, { 4, 0, 0 }, { 1, 2, 3 }, { 3, 1, 2 }, { 4, 2, 3 } }));
}

TEST(MapFiles, BinvoxRunsNeverExceed255)
{
  TempDir dir;
  DenseGrid grid(makeSpec(0.0, 0.0, 0.0, 1.0, 20, 1, 1, 0));  // D = 20: 8000 voxels, all empty
  writeBinvox(dir.file("e.binvox"), grid);
  const std::string bytes = readBytes(dir.file("e.binvox"));
  const std::size_t data = bytes.find("data\n") + 5;
  // 8000 = 31 * 255 + 95.
  ASSERT_EQ(bytes.size() - data, 2u * 32u);
  for (std::size_t pos = data; pos < bytes.size(); pos += 2)
  {
    EXPECT_EQ(bytes[pos], 0);
    EXPECT_EQ(static_cast<unsigned char>(bytes[pos + 1]), pos + 2 < bytes.size() ? 255u : 95u);
  }
}

/// Every leaf-resolution cell centre a (possibly pruned) leaf covers.
void addLeafCentres(const octomap::OcTree& tree, bool occupied, std::vector<std::array<double, 3>>& out)
{
  const double res = tree.getResolution();
  for (auto it = tree.begin_leafs(); it != tree.end_leafs(); ++it)
  {
    if (tree.isNodeOccupied(*it) != occupied)
      continue;
    const int n = 1 << (tree.getTreeDepth() - it.getDepth());
    const double half = it.getSize() / 2;
    const double lower[3] = { it.getX() - half, it.getY() - half, it.getZ() - half };
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b)
        for (int c = 0; c < n; ++c)
          out.push_back({ lower[0] + (a + 0.5) * res, lower[1] + (b + 0.5) * res, lower[2] + (c + 0.5) * res });
  }
}

bool sameWithin(const std::array<double, 3>& a, const std::array<double, 3>& b, double tol)
{
  return std::abs(a[0] - b[0]) <= tol && std::abs(a[1] - b[1]) <= tol && std::abs(a[2] - b[2]) <= tol;
}

TEST(MapFiles, BinvoxReadByOctomapBinvox2bt)
{
  const std::string tool = "/usr/bin/binvox2bt";
  if (!fs::exists(tool))
    GTEST_SKIP() << tool << " not installed (Debian package octomap-tools)";
  TempDir dir;
  writeBinvox(dir.file("g.binvox"), binvoxTestGrid());

  for (bool mark_free : { false, true })
  {
    const std::string out = dir.file(mark_free ? "free.bt" : "occupied.bt");
    const std::string command =
        tool + (mark_free ? " --mark-free" : "") + " -o " + out + " " + dir.file("g.binvox") + " > /dev/null 2>&1";
    ASSERT_EQ(std::system(command.c_str()), 0) << command;
    octomap::OcTree tree(0.1);
    ASSERT_TRUE(tree.readBinary(out)) << out;  // binvox2bt exits 0 even on a bad file
    EXPECT_DOUBLE_EQ(tree.getResolution(), 0.25);

    std::vector<std::array<double, 3>> occupied;
    addLeafCentres(tree, true, occupied);
    ASSERT_EQ(occupied.size(), BINVOX_CENTRES.size());
    for (const auto& centre : occupied)
    {
      const bool found = std::any_of(BINVOX_CENTRES.begin(), BINVOX_CENTRES.end(),
                                     [&](const std::array<double, 3>& c) { return sameWithin(c, centre, 1e-6); });
      EXPECT_TRUE(found) << "occupied leaf at " << centre[0] << " " << centre[1] << " " << centre[2];
    }
    if (mark_free)
    {
      // The cube is D = 5 cells on each side from the grid's min corner: 125 - 5 free voxels.
      std::vector<std::array<double, 3>> free;
      addLeafCentres(tree, false, free);
      EXPECT_EQ(free.size(), 120u);
      for (const auto& c : free)
      {
        EXPECT_TRUE(c[0] > -0.75 && c[0] < 0.5 && c[1] > 0.5 && c[1] < 1.75 && c[2] > 0.0 && c[2] < 1.25)
            << c[0] << " " << c[1] << " " << c[2];
      }
    }
  }
}

TEST(MapFiles, BinvoxRefusesCubesOverTheLimit)
{
  TempDir dir;
  DenseGrid grid(makeSpec(0.0, 0.0, 0.0, 0.05, MAX_BINVOX_DIM + 1, 1, 1, 0));
  try
  {
    writeBinvox(dir.file("big.binvox"), grid);
    FAIL() << "no exception";
  }
  catch (const MapBuilderError& e)
  {
    EXPECT_NE(std::string(e.what()).find("big.binvox"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("2049^3"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(directoryEntries(dir.path()).empty());
}

// ------------------------------------------------------------------ PNG

std::uint32_t bigEndian32(const std::string& bytes, std::size_t pos)
{
  return std::uint32_t(static_cast<unsigned char>(bytes[pos])) << 24 |
         std::uint32_t(static_cast<unsigned char>(bytes[pos + 1])) << 16 |
         std::uint32_t(static_cast<unsigned char>(bytes[pos + 2])) << 8 |
         std::uint32_t(static_cast<unsigned char>(bytes[pos + 3]));
}

TEST(MapFiles, PngDecodesToTheMapPixels)
{
  TempDir dir;
  const GridSpec spec = makeSpec(-3.25, 1.5, 0.0, 0.25, 7, 4, 1, 0);
  writePng(dir.file("m.png"), spec, testMap2d());
  const std::string png = readBytes(dir.file("m.png"));
  ASSERT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));

  std::vector<std::string> types;
  std::string ihdr, idat;
  std::uint32_t iend_crc = 0;
  for (std::size_t pos = 8; pos + 12 <= png.size();)
  {
    const std::uint32_t length = bigEndian32(png, pos);
    ASSERT_LE(pos + 12 + length, png.size());
    const std::string type = png.substr(pos + 4, 4);
    const std::string data = png.substr(pos + 8, length);
    const std::uint32_t crc = bigEndian32(png, pos + 8 + length);
    const std::string covered = type + data;  // the CRC covers type and data, not the length
    EXPECT_EQ(crc, std::uint32_t(crc32(0L, reinterpret_cast<const Bytef*>(covered.data()), uInt(covered.size()))))
        << type;
    types.push_back(type);
    if (type == "IHDR")
      ihdr = data;
    if (type == "IDAT")
      idat += data;
    if (type == "IEND")
      iend_crc = crc;
    pos += 12 + length;
  }
  ASSERT_GE(types.size(), 3u);
  EXPECT_EQ(types.front(), "IHDR");
  EXPECT_EQ(types.back(), "IEND");
  EXPECT_EQ(iend_crc, 0xAE426082u);  // the well-known CRC of an empty IEND chunk
  ASSERT_EQ(ihdr.size(), 13u);
  EXPECT_EQ(bigEndian32(ihdr, 0), 7u);
  EXPECT_EQ(bigEndian32(ihdr, 4), 4u);
  EXPECT_EQ(ihdr[8], 8);   // bit depth
  EXPECT_EQ(ihdr[9], 0);   // grayscale
  EXPECT_EQ(ihdr[10], 0);  // deflate
  EXPECT_EQ(ihdr[11], 0);  // adaptive filtering
  EXPECT_EQ(ihdr[12], 0);  // no interlace

  std::vector<unsigned char> raw(4 * (7 + 1) + 1);
  uLongf raw_size = raw.size();
  ASSERT_EQ(uncompress(raw.data(), &raw_size, reinterpret_cast<const Bytef*>(idat.data()), idat.size()), Z_OK);
  ASSERT_EQ(raw_size, 32u);
  for (int row = 0; row < 4; ++row)
  {
    EXPECT_EQ(raw[std::size_t(row * 8)], 0) << "filter of row " << row;
    for (int i = 0; i < 7; ++i)
      EXPECT_EQ(raw[std::size_t(row * 8 + 1 + i)], MAP_ROWS[row][i] == '#' ? 0 : 254) << "row " << row << " x " << i;
  }
}

// ------------------------------------------------------------------ writeAllMapFiles

BuiltMaps handMaps()
{
  BuiltMaps maps;
  maps.grid = DenseGrid(makeSpec(-3.25, 1.5, 0.0, 0.25, 7, 4, 2, 1));
  maps.grid.set(0, 0, 1, 1);
  maps.map2d = testMap2d();
  maps.octomap = serializeOctomap(maps.grid);
  return maps;
}

TEST(MapFiles, WriteAllWritesEveryFormat)
{
  TempDir dir;
  const std::string out = dir.file("new/sub");  // created with its parent
  const std::vector<std::string> written = writeAllMapFiles(out, "lab", handMaps());
  const std::vector<std::string> expected = { out + "/lab.pgm", out + "/lab.yaml",   out + "/lab.bt",
                                              out + "/lab.ot",  out + "/lab.binvox", out + "/lab.png" };
  EXPECT_EQ(written, expected);
  EXPECT_EQ(directoryEntries(out),
            (std::vector<std::string>{ "lab.binvox", "lab.bt", "lab.ot", "lab.pgm", "lab.png", "lab.yaml" }));
  EXPECT_EQ(readBytes(out + "/lab.binvox").substr(0, 34), "#binvox 1\ndim 7 7 7\ntranslate -3.2");
}

TEST(MapFiles, WriteAllFromMapsItFreesWritesTheSameFiles)
{
  // As the command-line tool builds them: no full payload (the .ot comes from the binary one) and
  // the maps handed over, freed as their files are written.
  TempDir dir;
  BuiltMaps kept = handMaps();
  kept.grid.set(3, 2, 0, 1);
  kept.grid.set(6, 3, 2, 1);
  kept.octomap = serializeOctomap(kept.grid);
  const std::vector<std::string> expected = writeAllMapFiles(dir.file("kept"), "lab", kept);
  BuiltMaps handed = kept;
  handed.octomap.full.clear();
  const std::vector<std::string> written = writeAllMapFiles(dir.file("handed"), "lab", std::move(handed));
  ASSERT_EQ(written.size(), expected.size());
  for (std::size_t f = 0; f < written.size(); ++f)
  {
    EXPECT_EQ(fs::path(written[f]).filename(), fs::path(expected[f]).filename());
    EXPECT_EQ(readBytes(written[f]), readBytes(expected[f])) << written[f];
  }
  EXPECT_TRUE(handed.grid.cells().empty());
  EXPECT_TRUE(handed.octomap.binary.empty());
  EXPECT_TRUE(handed.map2d.empty());
}

TEST(MapFiles, WriteAllPrintsNothing)
{
  TempDir dir;
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  writeAllMapFiles(dir.path(), "quiet", handMaps());
  const std::string out = testing::internal::GetCapturedStdout();
  const std::string err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(out, "");
  EXPECT_EQ(err, "");
}

TEST(MapFiles, WriteAllLeavesOutBinvoxOverTheLimit)
{
  TempDir dir;
  BuiltMaps maps;
  maps.grid = DenseGrid(makeSpec(0.0, 0.0, 0.0, 0.05, MAX_BINVOX_DIM + 1, 1, 1, 0));
  maps.map2d.assign(MAX_BINVOX_DIM + 1, 0);
  maps.octomap = serializeOctomap(maps.grid);
  const std::vector<std::string> written = writeAllMapFiles(dir.path(), "long", maps);
  EXPECT_EQ(written.size(), 5u);
  EXPECT_FALSE(fs::exists(dir.file("long.binvox")));
  EXPECT_TRUE(fs::exists(dir.file("long.png")));
}

TEST(MapFiles, WriteAllRejectsBadBasenames)
{
  TempDir dir;
  const BuiltMaps maps = handMaps();
  const std::vector<std::pair<std::string, std::string>> cases = {
    { "a/b", "\"a/b\"" }, { "..", "\"..\"" }, { ".", "\".\"" }, { "", "\"\"" }, { std::string("a\0b", 3), "\"a?b\"" },
  };
  for (const auto& [basename, shown] : cases)
  {
    try
    {
      writeAllMapFiles(dir.file("out"), basename, maps);
      ADD_FAILURE() << "no exception for " << shown;
    }
    catch (const MapBuilderError& e)
    {
      EXPECT_NE(std::string(e.what()).find("basename " + shown), std::string::npos) << e.what();
    }
  }
  EXPECT_TRUE(directoryEntries(dir.path()).empty());  // not even the directory was created
}

TEST(MapFiles, WriteAllRejectsAnUnwritableDirectory)
{
  TempDir dir;
  {
    std::ofstream(dir.file("plain")) << "x";
  }
  const std::string out = dir.file("plain/maps");
  try
  {
    writeAllMapFiles(out, "lab", handMaps());
    FAIL() << "no exception";
  }
  catch (const MapBuilderError& e)
  {
    EXPECT_NE(std::string(e.what()).find("output directory " + out), std::string::npos) << e.what();
  }
  EXPECT_EQ(directoryEntries(dir.path()), std::vector<std::string>{ "plain" });
  EXPECT_EQ(readBytes(dir.file("plain")), "x");
}

TEST(MapFiles, WriteAllRejectsMismatchedMapsBeforeWriting)
{
  TempDir dir;
  BuiltMaps maps = handMaps();
  maps.map2d.pop_back();
  EXPECT_THROW(writeAllMapFiles(dir.file("out"), "lab", maps), MapBuilderError);
  maps = handMaps();
  maps.octomap = OctomapPayload();
  EXPECT_THROW(writeAllMapFiles(dir.file("out"), "lab", maps), MapBuilderError);
  EXPECT_TRUE(directoryEntries(dir.path()).empty());
}

}  // namespace
}  // namespace map_builder::core