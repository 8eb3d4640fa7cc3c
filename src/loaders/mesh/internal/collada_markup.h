#pragma once

// Private to src/loaders: the markup of a COLLADA document found in one pass, for the rewrites of
// collada_leniency.h and the checks of collada_checks.h. Not an XML parser: it finds tags,
// comments and other markup (<?..?>, <!DOCTYPE>, CDATA) with their byte ranges and lines, which is
// all those need, and never fails.

#include <cstddef>
#include <string>
#include <vector>

namespace map_builder::core
{
namespace detail
{
/// One piece of markup: a start, end or empty-element tag, a comment, or anything else (<?..?>,
/// <!DOCTYPE>, CDATA), with its byte range and line.
struct Token
{
  enum Kind
  {
    OPEN,
    CLOSE,
    EMPTY,
    COMMENT,
    OTHER
  } kind = OTHER;
  std::size_t begin = 0, end = 0, line = 1;
  std::string name;
};

bool isXmlSpace(char c);

/// Whether text[begin, end) holds only XML white space.
bool blank(const std::string& text, std::size_t begin, std::size_t end);

/// Every piece of markup of `text`, in order.
std::vector<Token> tokenize(const std::string& text);

/// The value of attribute `name` of a start tag, or "".
std::string attribute(const std::string& text, const Token& token, const std::string& name);

/// Whether the start tag `token` has attribute `name`.
bool hasAttribute(const std::string& text, const Token& token, const std::string& name);

/// The index of the tag that closes tokens[open], or tokens.size().
std::size_t matchingClose(const std::vector<Token>& tokens, std::size_t open);

}  // namespace detail
}  // namespace map_builder::core
