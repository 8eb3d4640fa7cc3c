// The markup of a COLLADA document in one pass (collada_markup.h).

#include "loaders/mesh/internal/collada_markup.h"

#include <algorithm>

namespace map_builder::core
{
namespace detail
{
bool isXmlSpace(char c)
{
  return c == ' ' || c == '\t' || c == '\r' || c == '\n';
}

bool blank(const std::string& text, std::size_t begin, std::size_t end)
{
  return std::all_of(text.begin() + long(begin), text.begin() + long(end), isXmlSpace);
}

namespace
{
/// The end of the construct opened at `from` by `opener`, up to and including `closer`.
std::size_t endOf(const std::string& text, std::size_t from, const char* closer)
{
  const std::size_t at = text.find(closer, from);
  return at == std::string::npos ? text.size() : at + std::char_traits<char>::length(closer);
}

}  // namespace

std::vector<Token> tokenize(const std::string& text)
{
  std::vector<Token> tokens;
  std::size_t line = 1, counted = 0;  // lines counted up to byte `counted`
  for (std::size_t i = text.find('<'); i != std::string::npos; i = text.find('<', i))
  {
    line += std::size_t(std::count(text.begin() + long(counted), text.begin() + long(i), '\n'));
    counted = i;
    Token token;
    token.begin = i;
    token.line = line;
    if (text.compare(i, 4, "<!--") == 0)
    {
      token.kind = Token::COMMENT;
      token.end = endOf(text, i + 4, "-->");
    }
    else if (text.compare(i, 9, "<![CDATA[") == 0)
      token.end = endOf(text, i + 9, "]]>");
    else if (text.compare(i, 2, "<?") == 0 || text.compare(i, 2, "<!") == 0)
      token.end = endOf(text, i + 2, ">");
    else
    {
      const bool close = i + 1 < text.size() && text[i + 1] == '/';
      std::size_t n = i + (close ? 2 : 1);
      const std::size_t name_begin = n;
      while (n < text.size() && !isXmlSpace(text[n]) && text[n] != '>' && text[n] != '/')
        ++n;
      token.name = text.substr(name_begin, n - name_begin);
      char quote = 0;  // a quoted attribute value may hold '>'
      std::size_t end = n;
      for (; end < text.size(); ++end)
      {
        const char c = text[end];
        if (quote)
          quote = c == quote ? 0 : quote;
        else if (c == '"' || c == '\'')
          quote = c;
        else if (c == '>')
          break;
      }
      token.end = std::min(end + 1, text.size());
      token.kind = close ? Token::CLOSE : (text[token.end - 2] == '/' ? Token::EMPTY : Token::OPEN);
    }
    tokens.push_back(token);
    i = token.end;
  }
  return tokens;
}

namespace
{
/// Finds attribute `name` of a start tag: true and its value in `value` when it is there.
bool findAttribute(const std::string& text, const Token& token, const std::string& name, std::string& value)
{
  const std::string tag = text.substr(token.begin, token.end - token.begin);
  for (std::size_t p = tag.find(name); p != std::string::npos; p = tag.find(name, p + 1))
  {
    std::size_t q = p + name.size();
    if (p == 0 || !isXmlSpace(tag[p - 1]))
      continue;
    while (q < tag.size() && isXmlSpace(tag[q]))
      ++q;
    if (q >= tag.size() || tag[q] != '=')
      continue;
    for (++q; q < tag.size() && isXmlSpace(tag[q]);)
      ++q;
    if (q >= tag.size() || (tag[q] != '"' && tag[q] != '\''))
      continue;
    const std::size_t close = tag.find(tag[q], q + 1);
    if (close != std::string::npos)
    {
      value = tag.substr(q + 1, close - q - 1);
      return true;
    }
  }
  return false;
}
}  // namespace

std::string attribute(const std::string& text, const Token& token, const std::string& name)
{
  std::string value;
  findAttribute(text, token, name, value);
  return value;
}

bool hasAttribute(const std::string& text, const Token& token, const std::string& name)
{
  std::string value;
  return findAttribute(text, token, name, value);
}

std::size_t matchingClose(const std::vector<Token>& tokens, std::size_t open)
{
  int depth = 0;
  for (std::size_t k = open; k < tokens.size(); ++k)
  {
    if (tokens[k].name != tokens[open].name)
      continue;
    if (tokens[k].kind == Token::OPEN)
      ++depth;
    else if (tokens[k].kind == Token::CLOSE && --depth == 0)
      return k;
  }
  return tokens.size();
}

}  // namespace detail
}  // namespace map_builder::core
