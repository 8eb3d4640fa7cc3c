// COLLADA read as Gazebo 11 reads it where assimp 5.2 is stricter about text that is not geometry
// (collada_leniency.h gives the rules and the sources they follow). A one-pass tokenizer finds the
// markup, the rules mark byte ranges to drop, and the rewrite copies everything else unchanged.

#include "loaders/mesh/internal/collada_leniency.h"

#include <algorithm>
#include <map>

namespace map_builder::core
{
namespace detail
{
namespace
{
bool isXmlSpace(char c)
{
  return c == ' ' || c == '\t' || c == '\r' || c == '\n';
}

bool blank(const std::string& text, std::size_t begin, std::size_t end)
{
  return std::all_of(text.begin() + long(begin), text.begin() + long(end), isXmlSpace);
}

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

/// The end of the construct opened at `from` by `opener`, up to and including `closer`.
std::size_t endOf(const std::string& text, std::size_t from, const char* closer)
{
  const std::size_t at = text.find(closer, from);
  return at == std::string::npos ? text.size() : at + std::char_traits<char>::length(closer);
}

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

/// The value of attribute `name` of a start tag, or "".
std::string attribute(const std::string& text, const Token& token, const std::string& name)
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
      return tag.substr(q + 1, close - q - 1);
  }
  return "";
}

/// The index of the tag that closes tokens[open], or tokens.size().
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

/// Whether the <image> from tokens[open] to tokens[close] names a file or holds data.
bool imageHasSource(const std::string& text, const std::vector<Token>& tokens, std::size_t open, std::size_t close)
{
  for (std::size_t j = open + 1; j < close; ++j)
  {
    const Token& t = tokens[j];
    if (t.kind == Token::COMMENT)
      continue;
    if (t.name == "ref" || t.name == "data" || t.name == "hex")
      return true;
    if (t.name == "init_from" && t.kind == Token::OPEN && j + 1 < close && !blank(text, t.end, tokens[j + 1].begin))
      return true;
  }
  return false;
}

struct Cut
{
  std::size_t begin, end;
};

}  // namespace

bool relaxColladaForAssimp(const std::string& text, std::string& relaxed, std::vector<ColladaRelaxation>& applied)
{
  relaxed.clear();
  const std::vector<Token> tokens = tokenize(text);
  std::vector<Cut> cuts;
  std::vector<std::string> open_elements, node_names;
  // Per kind (camera, light): the instances of each node name, to drop when two nodes share one.
  std::map<std::string, std::vector<std::size_t>> instances[2];
  for (std::size_t k = 0; k < tokens.size(); ++k)
  {
    const Token& t = tokens[k];
    const bool between = k > 0 && k + 1 < tokens.size();
    if (t.kind == Token::COMMENT)
    {
      // Rule 4: a comment that stands between child elements of <vertices>.
      if (!open_elements.empty() && open_elements.back() == "vertices" && between &&
          blank(text, tokens[k - 1].end, t.begin) && blank(text, t.end, tokens[k + 1].begin))
      {
        cuts.push_back({ t.begin, t.end });
        applied.push_back({ 4, t.line });
      }
      continue;
    }
    if (t.name == "image" && (t.kind == Token::OPEN || t.kind == Token::EMPTY))
    {
      // Rule 2: an image with nothing to load.
      const std::size_t close = t.kind == Token::EMPTY ? k : matchingClose(tokens, k);
      if (close < tokens.size() && (t.kind == Token::EMPTY || !imageHasSource(text, tokens, k, close)))
      {
        cuts.push_back({ t.begin, tokens[close].end });
        applied.push_back({ 2, t.line });
        k = close;
        continue;
      }
    }
    if (t.kind == Token::OPEN && t.name == "color" && k + 1 < tokens.size() && tokens[k + 1].kind == Token::CLOSE &&
        tokens[k + 1].name == "color")
    {
      // Rule 1: blanks before the first number of a colour.
      std::size_t number = t.end;
      while (number < tokens[k + 1].begin && isXmlSpace(text[number]))
        ++number;
      if (number > t.end && number < tokens[k + 1].begin)
      {
        cuts.push_back({ t.end, number });
        applied.push_back({ 1, t.line });
      }
    }
    if ((t.kind == Token::OPEN || t.kind == Token::EMPTY) &&
        (t.name == "instance_camera" || t.name == "instance_light") && !node_names.empty() &&
        !node_names.back().empty())  // assimp gives a nameless node a name of its own: no clash
      instances[t.name == "instance_light"][node_names.back()].push_back(k);
    if (t.kind == Token::OPEN)
    {
      open_elements.push_back(t.name);
      if (t.name == "node")
        node_names.push_back(attribute(text, t, "name"));
    }
    else if (t.kind == Token::CLOSE)
    {
      if (!open_elements.empty() && open_elements.back() == t.name)
        open_elements.pop_back();
      if (t.name == "node" && !node_names.empty())
        node_names.pop_back();
    }
  }
  for (const auto& of_kind : instances)
  {
    // Rule 3: every instance of the kind, once two nodes of one name hold one.
    const bool clash = std::any_of(of_kind.begin(), of_kind.end(), [](const auto& e) { return e.second.size() > 1; });
    if (!clash)
      continue;
    for (const auto& entry : of_kind)
      for (std::size_t k : entry.second)
      {
        const std::size_t last = tokens[k].kind == Token::EMPTY ? k : matchingClose(tokens, k);
        if (last >= tokens.size())
          continue;
        cuts.push_back({ tokens[k].begin, tokens[last].end });
        applied.push_back({ 3, tokens[k].line });
      }
  }
  if (cuts.empty())
    return false;
  std::sort(cuts.begin(), cuts.end(), [](const Cut& a, const Cut& b) { return a.begin < b.begin; });
  std::sort(applied.begin(), applied.end(),
            [](const ColladaRelaxation& a, const ColladaRelaxation& b) { return a.line < b.line; });
  relaxed.reserve(text.size());
  std::size_t copied = 0;
  for (const Cut& cut : cuts)
  {
    if (cut.begin < copied)
      continue;  // inside a cut already made
    relaxed.append(text, copied, cut.begin - copied);
    copied = cut.end;
  }
  relaxed.append(text, copied, std::string::npos);
  return true;
}

}  // namespace detail
}  // namespace map_builder::core
