// COLLADA read as Gazebo 11 reads it where assimp 5.2 is stricter about text that is not geometry
// (collada_leniency.h gives the rules and the sources they follow). The markup is found in one pass
// (collada_markup.h), the rules mark byte ranges to drop, and the rewrite copies everything else unchanged.

#include "loaders/mesh/internal/collada_leniency.h"

#include <algorithm>
#include <map>

namespace map_builder::core
{
namespace detail
{
namespace
{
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
  return relaxColladaForAssimp(text, tokenize(text), relaxed, applied);
}

bool relaxColladaForAssimp(const std::string& text, const std::vector<Token>& tokens, std::string& relaxed,
                           std::vector<ColladaRelaxation>& applied)
{
  relaxed.clear();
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
