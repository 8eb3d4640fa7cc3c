// COLLADA documents checked before assimp reads them (collada_checks.h gives the checks and why).

#include "loaders/mesh/internal/collada_checks.h"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <map>
#include <utility>

#include "loaders/internal/loaders_internal.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
constexpr std::uint64_t HUGE_COUNT = std::numeric_limits<std::uint64_t>::max();

std::uint64_t plus(std::uint64_t a, std::uint64_t b)
{
  return a > HUGE_COUNT - b ? HUGE_COUNT : a + b;
}

std::uint64_t times(std::uint64_t a, std::uint64_t b)
{
  return b != 0 && a > HUGE_COUNT / b ? HUGE_COUNT : a * b;
}

/// A name from the file as a message shows it: quoted, cut after 80 characters.
std::string shown(const std::string& name)
{
  return quoted(name.size() > 80 ? name.substr(0, 80) + "..." : name);
}

std::string lineOf(const Token& token)
{
  return "line " + std::to_string(token.line);
}

/// An integer attribute as assimp's pugixml reads it; false when it is absent or not a number.
/// A negative value sets `negative`.
bool integerAttribute(const std::string& text, const Token& token, const std::string& name, std::uint64_t& value,
                      bool& negative)
{
  if (!hasAttribute(text, token, name))
    return false;
  const std::string raw = attribute(text, token, name);
  std::size_t i = 0;
  while (i < raw.size() && isXmlSpace(raw[i]))
    ++i;
  negative = i < raw.size() && raw[i] == '-';
  if (i < raw.size() && (raw[i] == '-' || raw[i] == '+'))
    ++i;
  if (i >= raw.size() || !std::isdigit(static_cast<unsigned char>(raw[i])))
    return false;
  value = 0;
  for (; i < raw.size() && std::isdigit(static_cast<unsigned char>(raw[i])); ++i)
    value = plus(times(value, 10), std::uint64_t(raw[i] - '0'));
  if (value == 0)
    negative = false;
  return true;
}

/// Calls `each` with every whitespace-separated word of the text of the element opened at
/// tokens[open] (its character data up to its end tag, comments left out) until `each` says stop.
template <typename Each>
void eachWord(const std::string& text, const std::vector<Token>& tokens, std::size_t open, Each each)
{
  if (tokens[open].kind != Token::OPEN)
    return;
  int depth = 0;
  for (std::size_t j = open + 1; j <= tokens.size(); ++j)
  {
    const std::size_t gap_end = j < tokens.size() ? tokens[j].begin : text.size();
    if (depth == 0)
    {
      std::size_t p = tokens[j - 1].end;
      while (p < gap_end)
      {
        while (p < gap_end && isXmlSpace(text[p]))
          ++p;
        const std::size_t start = p;
        while (p < gap_end && !isXmlSpace(text[p]))
          ++p;
        if (p > start && !each(start, p))
          return;
      }
    }
    if (j == tokens.size())
      return;
    const Token& t = tokens[j];
    if (t.kind == Token::CLOSE && depth == 0)
      return;
    if (t.kind == Token::OPEN)
      ++depth;
    else if (t.kind == Token::CLOSE)
      --depth;
  }
}

std::uint64_t countWords(const std::string& text, const std::vector<Token>& tokens, std::size_t open)
{
  std::uint64_t words = 0;
  eachWord(text, tokens, open,
           [&](std::size_t, std::size_t)
           {
             ++words;
             return true;
           });
  return words;
}

/// Check 1: a <p> holds integers only, none negative.
void checkIndexList(const std::string& path, const std::string& text, const std::vector<Token>& tokens,
                    std::size_t open)
{
  if (tokens[open].kind != Token::OPEN || open + 1 >= tokens.size())
    return;
  const std::size_t end = tokens[open + 1].begin;
  for (std::size_t i = tokens[open].end; i < end; ++i)
  {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    // Exactly what assimp's strtol10() and SkipSpacesAndLineEnd() step over.
    if (!std::isdigit(c) && c != ' ' && c != '\t' && c != '\r' && c != '\n' && c != '-' && c != '+')
    {
      char shown_char[48];
      std::snprintf(shown_char, sizeof(shown_char), std::isprint(c) ? "'%c'" : "byte 0x%02x", c);
      throw modelLoadError(path, "COLLADA <p> index list at line " +
                                     std::to_string(1 + std::count(text.begin(), text.begin() + long(i), '\n')) +
                                     " holds " + shown_char + ": only integers are allowed there");
    }
    if (c == '-')
    {
      std::size_t d = i + 1;
      std::string digits;
      while (d < end && std::isdigit(static_cast<unsigned char>(text[d])) && digits.size() < 20)
        digits += text[d++];
      if (digits.find_first_not_of('0') != std::string::npos)
        throw modelLoadError(path, "COLLADA <p> index list at line " +
                                       std::to_string(1 + std::count(text.begin(), text.begin() + long(i), '\n')) +
                                       " holds the negative index -" + digits +
                                       " (assimp would read it as 0 and connect that vertex instead)");
    }
  }
  if (tokens[open + 1].kind != Token::CLOSE)
  {
    // Markup inside a <p> (a comment, CDATA, an element): assimp reads only the text before it,
    // and nothing after; rare enough to leave to assimp, whose reader stops at the '<'.
  }
}

struct ArrayInfo
{
  std::uint64_t count = 0;
  std::size_t token = 0;
};

struct AccessorInfo
{
  std::size_t token = 0;
  std::string source;
  std::uint64_t count = 0, stride = 1, offset = 0, params = 0;
};

struct PrimitiveInfo
{
  std::size_t token = 0;
  std::uint64_t count = 0, offsets = 1, vcount_sum = 0;
  bool has_count = false;
};

struct WeightsInfo
{
  std::size_t token = 0;
  std::uint64_t count = 0, vcount_sum = 0, offsets = 1;
};

/// A <node> or <visual_scene> as assimp's node library and BuildHierarchy() see it.
struct NodeInfo
{
  std::size_t token = 0;
  std::string id, name;
  std::vector<std::size_t> children;
  std::vector<std::pair<std::string, std::size_t>> instances;  ///< url without '#', token of the <instance_node>
};

/// Adds the first `limit` numbers of the element at tokens[open] (a <vcount>) to `sum`.
void sumNumbers(const std::string& text, const std::vector<Token>& tokens, std::size_t open, std::uint64_t limit,
                std::uint64_t& sum)
{
  std::uint64_t seen = 0;
  eachWord(text, tokens, open,
           [&](std::size_t begin, std::size_t end)
           {
             std::uint64_t value = 0;
             for (std::size_t i = begin; i < end && std::isdigit(static_cast<unsigned char>(text[i])); ++i)
               value = plus(times(value, 10), std::uint64_t(text[i] - '0'));
             sum = plus(sum, value);
             return ++seen < limit;
           });
}

class DocumentCheck
{
public:
  DocumentCheck(const std::string& path, const std::string& text, const std::vector<Token>& tokens)
    : path_(path), text_(text), tokens_(tokens), most_numbers_(text.size() / 2 + 1)
  {
  }

  void run()
  {
    walk();
    for (const AccessorInfo& accessor : accessors_)
      checkAccessor(accessor);
    checkNodeGraph();
  }

private:
  [[noreturn]] void fail(const Token& token, const std::string& what, const std::string& reason) const
  {
    throw modelLoadError(path_, "COLLADA " + what + " at " + lineOf(token) + " " + reason);
  }

  std::string element(const Token& token) const
  {
    const std::string id = attribute(text_, token, "id");
    return "<" + token.name + (id.empty() ? std::string() : " id=" + shown(id)) + ">";
  }

  std::uint64_t count(const Token& token, const char* name, bool& present)
  {
    std::uint64_t value = 0;
    bool negative = false;
    present = integerAttribute(text_, token, name, value, negative);
    if (present && negative)
      fail(token, element(token), std::string("has the negative ") + name + " -" + std::to_string(value));
    return present ? value : 0;
  }

  void boundByFile(const Token& token, const std::string& what, std::uint64_t numbers) const
  {
    if (numbers > most_numbers_)
      fail(token, element(token),
           what + " " + std::to_string(numbers) + " numbers, more than the file's " + std::to_string(text_.size()) +
               " bytes can hold (at least 2 bytes each: a digit and a separator)");
  }

  void walk()
  {
    std::vector<std::size_t> open;  // indices into tokens_ of the open elements
    std::vector<std::size_t> node_stack;
    bool present = false;
    for (std::size_t k = 0; k < tokens_.size(); ++k)
    {
      const Token& t = tokens_[k];
      if (t.kind == Token::COMMENT || t.kind == Token::OTHER)
        continue;
      const std::string parent = open.empty() ? "" : tokens_[open.back()].name;
      if (t.kind == Token::CLOSE)
      {
        auto match = std::find_if(open.rbegin(), open.rend(), [&](std::size_t o) { return tokens_[o].name == t.name; });
        if (match == open.rend())
          continue;
        const std::size_t closed = *match;
        open.erase(std::next(match).base(), open.end());
        closeElement(closed, node_stack);
        continue;
      }
      if (t.kind == Token::OPEN && open.size() + 1 > MAX_COLLADA_NODE_DEPTH * 4)
        fail(t, "<" + t.name + ">",
             "is nested " + std::to_string(open.size() + 1) + " elements deep, more than the " +
                 std::to_string(MAX_COLLADA_NODE_DEPTH * 4) + " map_builder reads");
      const std::string& name = t.name;
      if (name == "p")
        checkIndexList(path_, text_, tokens_, k);
      else if (name == "float_array" || name == "Name_array" || name == "IDREF_array")
      {
        const std::uint64_t declared = count(t, "count", present);
        const std::uint64_t words = t.kind == Token::OPEN ? countWords(text_, tokens_, k) : 0;
        if (declared > words)
          fail(t, element(t),
               "declares count " + std::to_string(declared) + " but holds " + std::to_string(words) + " values");
        const std::string id = attribute(text_, t, "id");
        arrays_[id] = { declared, k };
      }
      else if (name == "accessor")
      {
        AccessorInfo accessor;
        accessor.token = k;
        accessor.source = attribute(text_, t, "source");
        accessor.count = count(t, "count", present);
        accessor.offset = count(t, "offset", present);
        const std::uint64_t stride = count(t, "stride", present);
        accessor.stride = present ? stride : 1;
        accessors_.push_back(accessor);
        if (t.kind == Token::OPEN)
          open_accessor_ = accessors_.size() - 1;
      }
      else if (name == "param" && parent == "accessor" && open_accessor_ < accessors_.size())
        ++accessors_[open_accessor_].params;
      else if (name == "triangles" || name == "polylist" || name == "polygons" || name == "lines" ||
               name == "linestrips" || name == "trifans" || name == "tristrips")
      {
        PrimitiveInfo primitive;
        primitive.token = k;
        primitive.count = count(t, "count", present);
        primitive.has_count = present;
        boundByFile(t, "declares " + std::to_string(primitive.count) + " primitives, at least", primitive.count);
        if (t.kind == Token::OPEN)
          primitive_ = primitive;
      }
      else if (name == "vertex_weights")
      {
        WeightsInfo weights;
        weights.token = k;
        weights.count = count(t, "count", present);
        boundByFile(t, "declares " + std::to_string(weights.count) + " weighted vertices, at least", weights.count);
        if (t.kind == Token::OPEN)
          weights_ = weights;
      }
      else if (name == "input" && (parent == primitive_name() || parent == "vertex_weights"))
      {
        const std::uint64_t offset = count(t, "offset", present);
        std::uint64_t& offsets = parent == "vertex_weights" ? weights_.offsets : primitive_.offsets;
        offsets = std::max(offsets, plus(offset, 1));
        boundByFile(t, "has an <input> offset of " + std::to_string(offset) + ", so every index takes", offsets);
      }
      else if (name == "vcount" && parent == "polylist")
        sumNumbers(text_, tokens_, k, primitive_.count, primitive_.vcount_sum);
      else if (name == "vcount" && parent == "vertex_weights")
        sumNumbers(text_, tokens_, k, weights_.count, weights_.vcount_sum);
      else if (name == "visual_scene" || name == "node")
        openNode(k, parent, node_stack);
      else if (name == "instance_node" && parent == "node" && !node_stack.empty())
      {
        const std::string url = attribute(text_, t, "url");
        if (!url.empty() && url[0] == '#')
          nodes_[node_stack.back()].instances.emplace_back(url.substr(1), k);
      }
      else if (name == "instance_visual_scene" && parent == "scene")
      {
        const std::string url = attribute(text_, t, "url");
        if (!url.empty() && url[0] == '#')
          scene_url_ = url.substr(1);
      }
      if (t.kind == Token::OPEN)
        open.push_back(k);
      else if (name == "visual_scene" || name == "node")
        closeElement(k, node_stack);
    }
  }

  std::string primitive_name() const { return primitive_.token < tokens_.size() ? tokens_[primitive_.token].name : ""; }

  void openNode(std::size_t k, const std::string& parent, std::vector<std::size_t>& node_stack)
  {
    const Token& t = tokens_[k];
    NodeInfo node;
    node.token = k;
    node.id = attribute(text_, t, "id");
    const bool is_scene = t.name == "visual_scene";
    node.name = hasAttribute(text_, t, "name") ? attribute(text_, t, "name") : (is_scene ? "Scene" : "");
    const std::size_t index = nodes_.size();
    nodes_.push_back(node);
    if (is_scene || (parent == "library_nodes" && node_stack.empty()))
      library_[nodes_[index].id] = index;  // ColladaParser's mNodeLibrary: the last of an id wins
    else if (!node_stack.empty() && parent == "node")
      nodes_[node_stack.back()].children.push_back(index);
    else if (!node_stack.empty() && parent == "visual_scene")
      nodes_[node_stack.back()].children.push_back(index);
    node_stack.push_back(index);
  }

  void closeElement(std::size_t k, std::vector<std::size_t>& node_stack)
  {
    const Token& t = tokens_[k];
    if ((t.name == "node" || t.name == "visual_scene") && !node_stack.empty() && nodes_[node_stack.back()].token == k)
      node_stack.pop_back();
    else if (k == primitive_.token)
    {
      // ReadPrimitives() reserves the indices it expects before it reads them.
      const std::string& name = t.name;
      const std::uint64_t per_primitive = name == "triangles" ? 3 : name == "lines" ? 2 : 0;
      const std::uint64_t expected =
          name == "polylist" ? primitive_.vcount_sum : times(per_primitive, primitive_.count);
      boundByFile(t,
                  "declares " + std::to_string(expected) + " vertices of " + std::to_string(primitive_.offsets) +
                      " indices each, at least",
                  times(expected, primitive_.offsets));
      primitive_ = PrimitiveInfo();
      primitive_.token = tokens_.size();
    }
    else if (k == weights_.token)
    {
      boundByFile(t,
                  "declares " + std::to_string(weights_.vcount_sum) + " weights of " +
                      std::to_string(weights_.offsets) + " indices each, at least",
                  times(weights_.vcount_sum, weights_.offsets));
      weights_ = WeightsInfo();
      weights_.token = tokens_.size();
    }
    else if (t.name == "accessor")
      open_accessor_ = std::size_t(-1);
  }

  void checkAccessor(const AccessorInfo& accessor) const
  {
    if (accessor.count == 0 || accessor.source.size() < 2 || accessor.source[0] != '#')
      return;
    const auto array = arrays_.find(accessor.source.substr(1));
    if (array == arrays_.end())
      return;  // assimp reports an unresolved source itself
    const std::uint64_t reach = plus(plus(accessor.offset, times(accessor.count - 1, accessor.stride)),
                                     std::max<std::uint64_t>(accessor.params, 1));
    if (reach > array->second.count)
      fail(tokens_[accessor.token], "<accessor> of source " + shown(accessor.source),
           "(count " + std::to_string(accessor.count) + ", stride " + std::to_string(accessor.stride) + ", offset " +
               std::to_string(accessor.offset) + ", " + std::to_string(accessor.params) +
               " params) reads up to value " + std::to_string(reach) + " of its array, which holds " +
               std::to_string(array->second.count) + " (" + lineOf(tokens_[array->second.token]) + ")");
  }

  /// ColladaLoader::ResolveNodeInstances(): the node library by id, else FindNode() in the scene.
  std::size_t resolve(const std::string& url, const std::map<std::string, std::size_t>& in_scene) const
  {
    const auto library = library_.find(url);
    if (library != library_.end())
      return library->second;
    const auto found = in_scene.find(url);
    return found == in_scene.end() ? std::size_t(-1) : found->second;
  }

  std::string nodeName(std::size_t n) const
  {
    const NodeInfo& node = nodes_[n];
    return "<" + tokens_[node.token].name + "> " + shown(node.name.empty() ? node.id : node.name) + " (" +
           lineOf(tokens_[node.token]) + ")";
  }

  void checkNodeGraph() const
  {
    const auto root_entry = library_.find(scene_url_);
    if (scene_url_.empty() || root_entry == library_.end())
      return;  // assimp refuses a document without a scene itself
    const std::size_t root = root_entry->second;
    // FindNode(): the first node of the scene's own tree, in pre-order, whose name or id matches.
    std::map<std::string, std::size_t> in_scene;
    for (std::vector<std::size_t> todo{ root }; !todo.empty();)
    {
      const std::size_t n = todo.back();
      todo.pop_back();
      in_scene.emplace(nodes_[n].name, n);
      in_scene.emplace(nodes_[n].id, n);
      todo.insert(todo.end(), nodes_[n].children.rbegin(), nodes_[n].children.rend());
    }
    // Depth-first over children and resolved instances, without recursion: a node met again on
    // the current path is a cycle; every finished node knows its expanded size and depth.
    std::vector<int> state(nodes_.size(), 0);  // 0 new, 1 on the path, 2 done
    std::vector<std::uint64_t> size(nodes_.size(), 0), depth(nodes_.size(), 0);
    struct Frame
    {
      std::size_t node;
      std::vector<std::pair<std::size_t, std::size_t>> next;  // (node, token of the <instance_node> or npos)
      std::size_t at = 0;
    };
    std::vector<Frame> path;
    auto enter = [&](std::size_t n)
    {
      Frame frame{ n, {}, 0 };
      for (const std::size_t child : nodes_[n].children)
        frame.next.emplace_back(child, std::size_t(-1));
      for (const auto& instance : nodes_[n].instances)
      {
        const std::size_t target = resolve(instance.first, in_scene);
        if (target != std::size_t(-1))
          frame.next.emplace_back(target, instance.second);
      }
      state[n] = 1;
      path.push_back(std::move(frame));
      if (path.size() > MAX_COLLADA_NODE_DEPTH)
        fail(tokens_[nodes_[n].token], "node " + shown(nodes_[n].name.empty() ? nodes_[n].id : nodes_[n].name),
             "lies " + std::to_string(path.size()) + " nodes deep (nested or instanced), more than the " +
                 std::to_string(MAX_COLLADA_NODE_DEPTH) + " map_builder reads");
    };
    enter(root);
    while (!path.empty())
    {
      Frame& frame = path.back();
      if (frame.at < frame.next.size())
      {
        const auto [next, instance_token] = frame.next[frame.at++];
        if (state[next] == 1)
        {
          std::string cycle;
          bool on = false;
          for (const Frame& f : path)
          {
            on = on || f.node == next;
            if (on)
              cycle += nodeName(f.node) + " -> ";
          }
          cycle += nodeName(next);
          fail(tokens_[instance_token], "<instance_node url=" + shown("#" + nodes_[next].id) + ">",
               "in " + nodeName(frame.node) + " instances a node that contains it: the cycle " + cycle +
                   " never ends (assimp would recurse until the stack overflows)");
        }
        if (state[next] == 0)
          enter(next);
        continue;
      }
      const std::size_t n = frame.node;
      std::uint64_t total = 1, deepest = 0;
      for (const auto& next : frame.next)
      {
        total = plus(total, size[next.first]);
        deepest = std::max(deepest, depth[next.first]);
      }
      size[n] = total;
      depth[n] = deepest + 1;
      state[n] = 2;
      if (depth[n] > MAX_COLLADA_NODE_DEPTH)
        fail(tokens_[nodes_[n].token], "node " + shown(nodes_[n].name.empty() ? nodes_[n].id : nodes_[n].name),
             "has instances " + std::to_string(depth[n]) + " nodes deep, more than the " +
                 std::to_string(MAX_COLLADA_NODE_DEPTH) + " map_builder reads");
      if (total > MAX_COLLADA_NODES)
        fail(tokens_[nodes_[n].token], "node " + shown(nodes_[n].name.empty() ? nodes_[n].id : nodes_[n].name),
             "expands through its <instance_node>s to " +
                 (total == HUGE_COUNT ? std::string("more than 2^64") : std::to_string(total)) +
                 " nodes, more than the " + std::to_string(MAX_COLLADA_NODES) + " map_builder builds");
      path.pop_back();
    }
  }

  const std::string& path_;
  const std::string& text_;
  const std::vector<Token>& tokens_;
  const std::uint64_t most_numbers_;
  std::map<std::string, ArrayInfo> arrays_;
  std::vector<AccessorInfo> accessors_;
  std::size_t open_accessor_ = std::size_t(-1);
  PrimitiveInfo primitive_{ std::size_t(-1) };
  WeightsInfo weights_{ std::size_t(-1) };
  std::vector<NodeInfo> nodes_;
  std::map<std::string, std::size_t> library_;
  std::string scene_url_;
};

}  // namespace

void checkColladaDocument(const std::string& path, const std::string& text, const std::vector<Token>& tokens)
{
  DocumentCheck(path, text, tokens).run();
}

}  // namespace detail
}  // namespace map_builder::core
