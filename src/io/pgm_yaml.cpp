// The map_server pair: `<base>.pgm` and `<base>.yaml`, as map_server's map_saver writes them.

#include <algorithm>
#include <cctype>
#include <cstdio>

#include "io/internal/map_files_internal.h"
#include "map_builder/io/map_files.h"
#include "map_builder/util/atomic_file.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"
#include "map_builder/util/text.h"

namespace map_builder::core
{
namespace
{
/// A YAML scalar for a file name: plain when that is unambiguous, else double-quoted.
std::string yamlScalar(const std::string& text)
{
  const bool plain = !text.empty() && std::all_of(text.begin(), text.end(),
                                                  [](char c) {
                                                    return std::isalnum(static_cast<unsigned char>(c)) || c == '.' ||
                                                           c == '_' || c == '-' || c == '+';
                                                  });
  if (plain && text[0] != '-')
    return text;
  std::string quoted = "\"";
  for (char c : text)
  {
    if (c == '"' || c == '\\')
      quoted += std::string("\\") + c;
    else if (static_cast<unsigned char>(c) < 0x20)
    {
      char escape[8];
      std::snprintf(escape, sizeof(escape), "\\x%02x", unsigned(static_cast<unsigned char>(c)));
      quoted += escape;
    }
    else
      quoted += c;
  }
  return quoted + "\"";
}
}  // namespace

namespace detail
{
void checkMap2d(const std::string& path, const GridSpec& spec, const std::vector<std::uint8_t>& map2d)
{
  if (spec.nx() < 1 || spec.ny() < 1 || map2d.size() != spec.layerCellCount())
    throw MapBuilderError("cannot write " + path + ": the 2D map has " + std::to_string(map2d.size()) +
                          " cells, the grid " + std::to_string(spec.nx()) + " x " + std::to_string(spec.ny()));
}
}  // namespace detail

std::vector<std::string> writeMapServerFiles(const std::string& base, const GridSpec& spec,
                                             const std::vector<std::uint8_t>& map2d)
{
  const int width = spec.nx(), height = spec.ny();
  detail::checkMap2d(base + ".pgm", spec, map2d);
  const std::string pgm_header = "P5\n# CREATOR: map_builder " + std::to_string(spec.grid_size) + " m/pix\n" +
                                 std::to_string(width) + " " + std::to_string(height) + "\n255\n";

  const std::string yaml = "image: " + yamlScalar(fileNameOf(base) + ".pgm") +
                           "\nresolution: " + formatRoundTrip(spec.grid_size) + "\norigin: [" +
                           formatRoundTrip(spec.origin_x) + ", " + formatRoundTrip(spec.origin_y) +
                           ", 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n\n";

  writeFileAtomically(base + ".pgm",
                      [&](AtomicFile& file)
                      {
                        file.write(pgm_header);
                        // Image rows run from the top (highest y) down, as map_saver writes them.
                        std::string line(std::size_t(width), '\0');
                        for (int row = 0; row < height; ++row)
                        {
                          const std::size_t j = std::size_t(height - 1 - row);
                          for (int i = 0; i < width; ++i)
                            line[std::size_t(i)] =
                                char(detail::mapPixel(map2d[std::size_t(i) + std::size_t(width) * j]));
                          file.write(line);
                        }
                      });
  writeFileAtomically(base + ".yaml", yaml);
  return { base + ".pgm", base + ".yaml" };
}

}  // namespace map_builder::core
