#include "map_builder/util/text.h"

#include <algorithm>
#include <sstream>

namespace map_builder::core
{
std::string toLower(std::string text)
{
  // Not std::tolower: its result depends on the process locale, and file names and URI schemes must not.
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return c >= 'A' && c <= 'Z' ? char(c - 'A' + 'a') : char(c); });
  return text;
}

bool endsWith(const std::string& text, const std::string& suffix)
{
  return text.size() >= suffix.size() && text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string directoryOf(const std::string& path)
{
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? "." : (slash == 0 ? "/" : path.substr(0, slash));
}

std::string fileNameOf(const std::string& path)
{
  const std::size_t slash = path.find_last_of('/');
  return slash == std::string::npos ? path : path.substr(slash + 1);
}

namespace
{
/// The first `keep` bytes of `value` (fewer, not to cut a UTF-8 sequence), then "... (N bytes)".
std::string cut(const std::string& value, std::size_t keep)
{
  // Back to the start of a UTF-8 sequence: continuation bytes are 10xxxxxx.
  while (keep > 0 && (static_cast<unsigned char>(value[keep]) & 0xC0) == 0x80)
    --keep;
  return value.substr(0, keep) + "... (" + std::to_string(value.size()) + " bytes)";
}
}  // namespace

std::string clipped(const std::string& value, std::size_t max)
{
  return value.size() <= max ? value : cut(value, max / 2);
}

std::string clippedMessage(const std::string& message, std::size_t max)
{
  std::string out;
  std::size_t begin = 0;
  for (std::size_t at = 0; at <= message.size(); ++at)
  {
    const bool end = at == message.size();
    if (!end && std::string("[]'\"<>").find(message[at]) == std::string::npos)
      continue;
    out += clipped(message.substr(begin, at - begin));
    if (!end)
      out += message[at];
    begin = at + 1;
  }
  return out.size() <= max ? out : cut(out, max);
}

std::vector<std::string> splitNonEmpty(const std::string& text, char separator)
{
  std::vector<std::string> pieces;
  std::istringstream in(text);
  for (std::string piece; std::getline(in, piece, separator);)
    if (!piece.empty())
      pieces.push_back(piece);
  return pieces;
}

}  // namespace map_builder::core
