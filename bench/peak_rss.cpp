#include "peak_rss.h"

#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

namespace map_builder::bench
{
double procStatusBytes(const char* field)
{
  std::ifstream status("/proc/self/status");
  std::string line;
  const std::size_t length = std::strlen(field);
  while (std::getline(status, line))
  {
    if (line.compare(0, length, field) == 0 && line.size() > length && line[length] == ':')
    {
      return std::atof(line.c_str() + length + 1) * 1024.0;
    }
  }
  return -1.0;
}

bool resetPeakRss()
{
  std::ofstream clear("/proc/self/clear_refs");
  clear << "5";
  clear.flush();
  return bool(clear);
}

}  // namespace map_builder::bench
