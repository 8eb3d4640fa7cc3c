#pragma once

// The fuzzing entry points, shared by the libFuzzer targets (test/fuzz/fuzz_*.cpp) and by the
// gtest that replays the corpus and every stored crash (test/core/test_fuzz_regressions.cpp).
// Each returns "" when the input was handled as the contract says (decoded, or refused with the
// core's typed error naming the input) and otherwise a description of the violation.

#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "map_builder/io/probability_archive.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/util/errors.h"

namespace map_builder::fuzz
{
/// A private scratch directory for this process (several fuzz jobs and tests may run at once),
/// removed at exit.
inline const std::string& scratchDirectory()
{
  struct Scratch
  {
    std::string path;
    Scratch()
    {
      const char* tmp = std::getenv("TMPDIR");
      path = std::string(tmp && *tmp ? tmp : "/tmp") + "/map_builder_fuzz_" + std::to_string(::getpid());
      std::filesystem::create_directories(path);
    }
    ~Scratch()
    {
      std::error_code ignored;
      std::filesystem::remove_all(path, ignored);
    }
  };
  static const Scratch scratch;
  return scratch.path;
}

inline void writeFile(const std::string& path, const std::uint8_t* data, std::size_t size)
{
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
}

inline bool contains(const std::string& text, const std::string& part)
{
  return text.find(part) != std::string::npos;
}

inline bool sameArchive(const core::ProbabilityArchive& a, const core::ProbabilityArchive& b)
{
  return a.model_name == b.model_name && a.time.toString() == b.time.toString() && a.spec == b.spec &&
         a.probability == b.probability;
}

/**
 * decodeArchive() on the bytes and readArchive() on the same bytes in a file must agree: both
 * refuse with an ArchiveError naming the source, or both return the same archive, which then
 * holds only what the reader promises and re-encodes to exactly the input bytes.
 */
inline std::string runArchiveReader(const std::uint8_t* data, std::size_t size)
{
  const std::string bytes(reinterpret_cast<const char*>(data), size);
  const std::string source = "fuzz-input.map";
  const std::string path = scratchDirectory() + "/input.map";
  writeFile(path, data, size);

  bool decoded = false, read = false;
  core::ProbabilityArchive from_bytes, from_file;
  try
  {
    from_bytes = core::decodeArchive(bytes, source);
    decoded = true;
  }
  catch (const core::ArchiveError& e)
  {
    if (!contains(e.what(), source))
      return std::string("decodeArchive error does not name the source: ") + e.what();
  }
  catch (const std::exception& e)
  {
    return std::string("decodeArchive threw a non-ArchiveError: ") + e.what();
  }
  try
  {
    from_file = core::readArchive(path);
    read = true;
  }
  catch (const core::ArchiveError& e)
  {
    if (!contains(e.what(), path))
      return std::string("readArchive error does not name the file: ") + e.what();
  }
  catch (const std::exception& e)
  {
    return std::string("readArchive threw a non-ArchiveError: ") + e.what();
  }

  if (decoded != read)
    return std::string("decodeArchive ") + (decoded ? "accepted" : "refused") + " what readArchive " +
           (read ? "accepted" : "refused");
  if (!decoded)
    return "";
  if (!sameArchive(from_bytes, from_file))
    return "decodeArchive and readArchive returned different archives";
  if (from_bytes.probability.size() != from_bytes.spec.cellCount())
    return "decoded probability count differs from the grid's cell count";
  for (double p : from_bytes.probability)
    if (!(p >= 0.0 && p <= 1.0))
      return "decoded a probability outside [0, 1]";
  bool ascii = true;
  for (unsigned char c : from_bytes.model_name)
    ascii = ascii && c < 0x80;
  if (ascii)
  {
    try
    {
      if (core::encodeArchive(from_bytes) != bytes)
        return "an accepted archive does not re-encode to the same bytes";
    }
    catch (const std::exception& e)
    {
      return std::string("an accepted archive cannot be re-encoded: ") + e.what();
    }
  }
  return "";
}

/// The model file extensions the first input byte chooses from: both back ends, four parsers.
inline const char* modelExtension(std::uint8_t selector)
{
  static const char* const EXTENSIONS[] = { ".wrl", ".obj", ".stl", ".dae" };
  return EXTENSIONS[selector % 4];
}

/**
 * loadModel() on a file holding data[1..] under the extension data[0] selects must return a
 * non-empty mesh with every coordinate finite and within 1e9 m, or throw a ModelLoadError
 * naming the file.
 */
inline std::string runModelLoader(const std::uint8_t* data, std::size_t size)
{
  if (size == 0)
    return "";
  const std::string path = scratchDirectory() + "/input" + modelExtension(data[0]);
  writeFile(path, data + 1, size - 1);
  std::string fault;
  try
  {
    const core::LoadedModel model = core::loadModel(path);
    if (model.mesh.empty())
      fault = "loadModel returned an empty mesh";
    for (const core::Triangle& triangle : model.mesh.triangles)
      for (int v = 0; v < 3 && fault.empty(); ++v)
        if (!triangle[v].allFinite() || triangle[v].cwiseAbs().maxCoeff() > 1e9)
          fault = "loadModel returned a vertex that is not finite or beyond 1e9 m";
  }
  catch (const core::ModelLoadError& e)
  {
    if (!contains(e.what(), path))
      fault = std::string("loadModel error does not name the file: ") + e.what();
  }
  catch (const std::exception& e)
  {
    fault = std::string("loadModel threw a non-ModelLoadError: ") + e.what();
  }
  std::remove(path.c_str());
  return fault;
}

}  // namespace map_builder::fuzz
