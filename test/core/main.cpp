#include <gtest/gtest.h>
#include <stdlib.h>

#include <cstdlib>
#include <filesystem>
#include <string>

int main(int argc, char** argv)
{
  ::testing::InitGoogleTest(&argc, argv);
  // Whatever loads through the load cache here (the CLI the tests run included) keeps it in a
  // folder of this run, never in the user's ~/.cache; the cache's own tests name folders of their own.
  std::string cache = ::testing::TempDir() + "map_builder_test_cache_XXXXXX";
  if (mkdtemp(&cache[0]) == nullptr)
    return 1;
  setenv("XDG_CACHE_HOME", cache.c_str(), 1);
  const int status = RUN_ALL_TESTS();
  std::error_code ignored;
  std::filesystem::remove_all(cache, ignored);
  return status;
}
