#pragma once
// The SDF tests' fixture: files written into a fresh folder, worlds around a few models, and the
// check that a load fails with a one-line ModelLoadError naming the file and the reason.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>

#include "map_builder/loaders/model_loader.h"
#include "map_builder/util/errors.h"
#include "test_helpers.h"

namespace map_builder::core::test
{
/// Expects loadModel(path) to fail with a ModelLoadError holding every fragment; returns its
/// message (empty, with a failure recorded, when the model loaded).
inline std::string expectLoadError(const std::string& path, std::initializer_list<std::string> fragments,
                                   const ModelLoadOptions& options = ModelLoadOptions())
{
  try
  {
    loadModel(path, ModelPlacement(), options);
  }
  catch (const ModelLoadError& e)
  {
    const std::string message = e.what();
    for (const std::string& fragment : fragments)
      EXPECT_NE(message.find(fragment), std::string::npos) << "'" << fragment << "' not in: " << message;
    return message;
  }
  ADD_FAILURE() << "no ModelLoadError for " << path;
  return "";
}

/// Writes test files into a fresh folder, removed afterwards.
class SdfFiles : public ::testing::Test
{
protected:
  std::string write(const std::string& name, const std::string& text)
  {
    const std::string path = dir_ + "/" + name;
    std::filesystem::create_directories(std::filesystem::path(path).parent_path());
    std::ofstream(path) << text;
    return path;
  }
  /// A world file of `models` (SDF elements inside <world>).
  std::string writeWorld(const std::string& name, const std::string& models, const std::string& version = "1.7")
  {
    return write(name, "<?xml version=\"1.0\"?>\n<sdf version=\"" + version + "\">\n<world name=\"w\">\n" + models +
                           "\n</world>\n</sdf>\n");
  }
  void expectError(const std::string& path, std::initializer_list<std::string> fragments,
                   const ModelLoadOptions& options = ModelLoadOptions())
  {
    const std::string message = expectLoadError(path, fragments, options);
    if (message.empty())
      return;
    EXPECT_NE(message.find(path), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << "multi-line message: " << message;
  }
  const TempDir temp_{ "map_builder_sdf_test" };
  const std::string dir_ = temp_.path();
};

/// A model of one box collision: `pose` and `size` as SDF writes them.
inline std::string boxModel(const std::string& name, const std::string& pose, const std::string& size,
                            bool is_static = true)
{
  return "<model name=\"" + name + "\"><static>" + (is_static ? "true" : "false") + "</static><pose>" + pose +
         "</pose><link name=\"link\"><collision name=\"collision\"><geometry><box><size>" + size +
         "</size></box></geometry></collision></link></model>\n";
}

}  // namespace map_builder::core::test
