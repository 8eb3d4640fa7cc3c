#pragma once

#include <string>
#include <vector>

namespace map_builder::core
{
/// `text` with the ASCII letters A-Z in lower case; every other byte (UTF-8 included) unchanged.
std::string toLower(std::string text);

/// Whether `text` ends with `suffix`, byte for byte (so case-sensitive; compare toLower() texts for file types).
bool endsWith(const std::string& text, const std::string& suffix);

/// The folder part of a path, as dirname(1) without its corner cases: "." for a bare name, "/" for a file in the root.
std::string directoryOf(const std::string& path);

/// The last element of a path (everything after its last '/').
std::string fileNameOf(const std::string& path);

/// The pieces of `text` between `separator`s, empty ones dropped ("a::b:" at ':' is {"a", "b"}; "" is {}).
std::vector<std::string> splitNonEmpty(const std::string& text, char separator);

}  // namespace map_builder::core
