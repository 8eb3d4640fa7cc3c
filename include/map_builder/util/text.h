#pragma once

#include <cstddef>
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

/**
 * The most of one value (a name, a URI, a number as written, a line of another program's output)
 * that a message quotes. Messages never echo a whole value of unbounded size: a longer one is
 * cut by clipped(), and the message says where the value is instead.
 */
constexpr std::size_t MAX_QUOTED_BYTES = 256;

/**
 * `value` whole when it has at most `max` bytes; else its first `max` / 2 bytes (never a partial
 * UTF-8 sequence), then "... (N bytes)" with its full size.
 */
std::string clipped(const std::string& value, std::size_t max = MAX_QUOTED_BYTES);

/**
 * Another library's message (sdformat, urdfdom, TinyXML, a subprocess's stderr), which may quote
 * a value of the file whole, with each part between the delimiters [ ] ' " < > longer than
 * MAX_QUOTED_BYTES clipped(), and the whole cut after `max` bytes.
 */
std::string clippedMessage(const std::string& message, std::size_t max = 4 * MAX_QUOTED_BYTES);

/// The pieces of `text` between `separator`s, empty ones dropped ("a::b:" at ':' is {"a", "b"}; "" is {}).
std::vector<std::string> splitNonEmpty(const std::string& text, char separator);

}  // namespace map_builder::core
