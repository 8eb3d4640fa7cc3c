// libFuzzer target: the probability archive reader (decodeArchive and readArchive, cross-checked).
#include <cstdio>
#include <cstdlib>

#include "fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  const std::string fault = map_builder::fuzz::runArchiveReader(data, size);
  if (!fault.empty())
  {
    std::fprintf(stderr, "contract violation: %s\n", fault.c_str());
    std::abort();
  }
  return 0;
}
