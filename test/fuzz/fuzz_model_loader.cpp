// libFuzzer target: loadModel() on a file whose extension (.wrl .obj .stl .dae) the first byte picks.
#include <cstdio>
#include <cstdlib>

#include "fuzz_targets.h"

// Both parsers leak on some malformed input: Coin3D the field instances of a PROTO declaration
// whose file fails to parse later, assimp's OBJ importer the mesh it was building when it throws.
// Those leaks are inside the libraries (and the node reads its model once), so ASan builds ignore
// allocations made by them; allocations made by map_builder are still checked.
extern "C" const char* __lsan_default_suppressions()
{
  return "leak:libCoin.so\nleak:libassimp.so\n";
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size)
{
  const std::string fault = map_builder::fuzz::runModelLoader(data, size);
  if (!fault.empty())
  {
    std::fprintf(stderr, "contract violation: %s\n", fault.c_str());
    std::abort();
  }
  return 0;
}
