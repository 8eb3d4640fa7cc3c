// Replays the fuzzing seed corpus and every stored crashing input (test/fuzz/corpus/<target>/ and
// test/fuzz/regressions/<target>/) through the fuzz targets' entry points: each input must be
// handled as the contract says (decoded, or refused with a typed error naming the input).
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "../fuzz/fuzz_targets.h"

// Both parsers leak on some malformed input: Coin3D the field instances of a PROTO declaration
// whose file fails to parse later, assimp's OBJ importer the mesh it was building when it throws.
// Those leaks are inside the libraries (and the node reads its model once), so ASan builds ignore
// allocations made by them; allocations made by map_builder are still checked.
extern "C" const char* __lsan_default_suppressions()
{
  return "leak:libCoin.so\nleak:libassimp.so\n";
}

namespace map_builder::fuzz
{
namespace
{
namespace fs = std::filesystem;

std::vector<fs::path> inputsOf(const std::string& target)
{
  std::vector<fs::path> files;
  for (const char* folder : { "corpus", "regressions" })
  {
    const fs::path dir = fs::path(MAP_BUILDER_SOURCE_DIR) / "test" / "fuzz" / folder / target;
    if (!fs::is_directory(dir))
      continue;
    for (const fs::directory_entry& entry : fs::recursive_directory_iterator(dir))
      if (entry.is_regular_file() && entry.path().filename().string()[0] != '.')
        files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<std::uint8_t> contentOf(const fs::path& path)
{
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

template <typename EntryPoint>
void replay(const std::string& target, EntryPoint entry_point, std::size_t minimum_inputs)
{
  const std::vector<fs::path> files = inputsOf(target);
  // The seed corpus is part of the repository: an empty list means the paths are wrong.
  ASSERT_GE(files.size(), minimum_inputs) << "inputs of target " << target;
  for (const fs::path& file : files)
  {
    const std::vector<std::uint8_t> data = contentOf(file);
    EXPECT_EQ(entry_point(data.data(), data.size()), "") << file;
  }
}

TEST(FuzzRegressions, ArchiveReaderHandlesEveryStoredInput)
{
  replay("archive", runArchiveReader, 20);
}

TEST(FuzzRegressions, ModelLoaderHandlesEveryStoredInput)
{
  replay("model", runModelLoader, 15);
}

// The entry points themselves must be able to fail, or the replay above proves nothing.
TEST(FuzzRegressions, ArchiveEntryPointAcceptsAValidArchiveAndRefusesACorruptOne)
{
  // "m\0", 2024-01-02 03:04:05, origin 0 0 0, size 1.0, 1 x 1 x (1 + 0) cells, probability 0.5.
  std::vector<std::uint8_t> bytes = { 'm', 0, 0xe8, 0x07, 1, 0, 2, 0, 3, 0, 4, 0, 5, 0 };
  bytes.insert(bytes.end(), 24, 0);                              // origin_x, origin_y, origin_z
  const std::uint8_t one[] = { 0, 0, 0, 0, 0, 0, 0xf0, 0x3f };   // 1.0
  const std::uint8_t half[] = { 0, 0, 0, 0, 0, 0, 0xe0, 0x3f };  // 0.5
  bytes.insert(bytes.end(), one, one + 8);
  for (std::uint8_t count : { 1, 0, 1, 0, 1, 0, 0, 0 })
    bytes.push_back(count);
  bytes.insert(bytes.end(), half, half + 8);
  ASSERT_EQ(bytes.size(), 2u + 12u + 32u + 8u + 8u);
  EXPECT_EQ(runArchiveReader(bytes.data(), bytes.size()), "");
  const core::ProbabilityArchive decoded = core::decodeArchive(std::string(bytes.begin(), bytes.end()), "hand-made");
  EXPECT_EQ(decoded.model_name, "m");
  EXPECT_EQ(decoded.probability, std::vector<double>{ 0.5 });
  bytes.back() = 0x7f;  // 0.5 -> NaN: refused, and the entry point is still content
  EXPECT_EQ(runArchiveReader(bytes.data(), bytes.size()), "");
  EXPECT_THROW(core::decodeArchive(std::string(bytes.begin(), bytes.end()), "hand-made"), core::ArchiveError);
}

TEST(FuzzRegressions, ModelEntryPointPicksTheExtensionFromTheFirstByte)
{
  EXPECT_STREQ(modelExtension(0), ".wrl");
  EXPECT_STREQ(modelExtension(1), ".obj");
  EXPECT_STREQ(modelExtension(2), ".stl");
  EXPECT_STREQ(modelExtension(7), ".dae");
  // One OBJ triangle loads, and the scratch file it went through is gone afterwards.
  const std::string obj = std::string(1, '\1') + "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  EXPECT_EQ(runModelLoader(reinterpret_cast<const std::uint8_t*>(obj.data()), obj.size()), "");
  EXPECT_FALSE(fs::exists(scratchDirectory() + "/input.obj"));
}

// Found while testing hostile models: Coin3D followed these until the stack overflowed or forever.
class VrmlReferenceGuard : public ::testing::Test
{
protected:
  void SetUp() override
  {
    dir_ = fs::path(scratchDirectory()) / "vrml_guard";
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& body)
  {
    const std::string path = (dir_ / name).string();
    std::ofstream(path) << "#VRML V2.0 utf8\n" << body;
    return path;
  }
  static std::string loadError(const std::string& path)
  {
    try
    {
      core::loadModel(path);
    }
    catch (const core::ModelLoadError& e)
    {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(VrmlReferenceGuard, InlineOfItselfIsACycle)
{
  const std::string path = write("self.wrl", "Inline { url \"self.wrl\" }\nShape { geometry Box { } }\n");
  const std::string error = loadError(path);
  EXPECT_NE(error.find("cycle"), std::string::npos) << error;
  EXPECT_NE(error.find(path), std::string::npos) << error;
}

TEST_F(VrmlReferenceGuard, InlineCycleThroughAnotherFileNamesBoth)
{
  const std::string a = write("a.wrl", "Inline { url \"b.wrl\" }\n");
  write("b.wrl", "Shape { geometry Box { } }\nInline { url \"a.wrl\" }\n");
  const std::string error = loadError(a);
  EXPECT_NE(error.find("cycle"), std::string::npos) << error;
  EXPECT_NE(error.find("b.wrl"), std::string::npos) << error;
}

TEST_F(VrmlReferenceGuard, InlineOfItselfInsideAProtoIsACycle)
{
  const std::string path =
      write("proto.wrl", "PROTO P [ ] { Group { children [ Inline { url \"proto.wrl\" } ] } }\nP { }\nP { }\n");
  EXPECT_NE(loadError(path).find("cycle"), std::string::npos) << loadError(path);
}

TEST_F(VrmlReferenceGuard, ExternProtoOfItselfIsACycle)
{
  const std::string path = write("extern.wrl", "EXTERNPROTO Foo [ ] \"extern.wrl#Foo\"\nFoo { }\n");
  EXPECT_NE(loadError(path).find("cycle"), std::string::npos) << loadError(path);
}

TEST_F(VrmlReferenceGuard, DevicesAreNotRead)
{
  EXPECT_NE(loadError(write("zero.wrl", "Inline { url \"/dev/zero\" }\n")).find("not a regular file"),
            std::string::npos);
  EXPECT_NE(loadError(write("ezero.wrl", "EXTERNPROTO F [ ] \"/dev/zero#F\"\nF { }\n")).find("not a regular file"),
            std::string::npos);
}

TEST_F(VrmlReferenceGuard, MissingNestedInlineIsAnError)
{
  // Before the guard, only an unread Inline of the model file itself was noticed.
  const std::string top = write("top.wrl", "Inline { url \"mid.wrl\" }\n");
  write("mid.wrl", "Shape { geometry Box { } }\nInline { url \"no_such_leaf.wrl\" }\n");
  const std::string error = loadError(top);
  EXPECT_NE(error.find("no_such_leaf.wrl"), std::string::npos) << error;
}

TEST_F(VrmlReferenceGuard, DeepButFiniteNestingLoadsAndRunawayNestingIsRefused)
{
  // Each level a Box (12 triangles) and an Inline of the next; the last level only a Box.
  auto chain = [this](const std::string& prefix, int levels)
  {
    for (int i = 0; i < levels; ++i)
      write(prefix + std::to_string(i) + ".wrl",
            "Shape { geometry Box { } }\nInline { url \"" + prefix + std::to_string(i + 1) + ".wrl\" }\n");
    write(prefix + std::to_string(levels) + ".wrl", "Shape { geometry Box { } }\n");
    return (dir_ / (prefix + "0.wrl")).string();
  };
  EXPECT_EQ(core::loadModel(chain("ok", 10)).mesh.size(), 11u * 12u);
  EXPECT_NE(loadError(chain("deep", 40)).find("nested more than 32 deep"), std::string::npos);
}

}  // namespace
}  // namespace map_builder::fuzz
