// A small XML scanner (see xml_text.h). Rules for the leniencies follow TinyXML 2.6's
// TiXmlAttribute::Parse() (unquoted values) and TiXmlNode::Identify() (declarations anywhere), and
// tinyxml2 9's XMLNode::ParseDeep() (declarations only before any other node).

#include "loaders/gazebo/internal/xml_text.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <system_error>

#include "map_builder/util/text.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
bool isSpace(char c)
{
  return c == ' ' || c == '\t' || c == '\r' || c == '\n';
}

/// Name characters as XML allows them (ASCII part) and any byte of a UTF-8 sequence.
bool isNameChar(char c)
{
  const unsigned char u = static_cast<unsigned char>(c);
  return std::isalnum(u) || c == '_' || c == ':' || c == '-' || c == '.' || u >= 0x80;
}

class Scanner
{
public:
  explicit Scanner(const std::string& text) : text_(text) {}

  XmlScan run()
  {
    while (pos_ < text_.size())
    {
      const std::size_t lt = text_.find('<', pos_);
      // Character data up to the next markup (or the end): one text node of the open element.
      if (!withinBound(pos_, lt == std::string::npos ? text_.size() : lt,
                       [this] { return "the text of " + openName(); }))
        return stopped();
      if (lt == std::string::npos)
        break;
      moveTo(lt);
      if (!next())
        return stopped();
    }
    scan_.complete = open_.empty();
    return scan_;
  }

private:
  XmlScan stopped()
  {
    scan_.complete = false;
    return scan_;
  }

  /// "<name>" of the innermost open element, "the top level" outside every element.
  std::string openName() const
  {
    return open_.empty() ? std::string("the top level")
                         : "<" + clipped(scan_.elements[std::size_t(open_.back())].name) + ">";
  }

  /// "<name>" of the start tag being read.
  std::string openTag() const { return "<" + clipped(tag_) + ">"; }

  /// False, with the overrun recorded, when [begin, end) is longer than MAX_XML_VALUE_BYTES; `what` names it.
  template <typename What>
  bool withinBound(std::size_t begin, std::size_t end, const What& what)
  {
    if (end - begin <= MAX_XML_VALUE_BYTES)
      return true;
    const int line = line_ + int(std::count(text_.begin() + long(pos_), text_.begin() + long(begin), '\n'));
    scan_.overrun = XmlOverrun{ line, what(), end - begin, end == text_.size() };
    return false;
  }

  /// The end of `terminator` after pos_, or the end of the text; false (an overrun) when that is too far.
  template <typename What>
  bool markupWithinBound(const char* terminator, const What& what)
  {
    const std::size_t end = text_.find(terminator, pos_);
    return withinBound(pos_, end == std::string::npos ? text_.size() : end, what);
  }

  void moveTo(std::size_t to)
  {
    line_ += int(std::count(text_.begin() + long(pos_), text_.begin() + long(to), '\n'));
    pos_ = to;
  }

  bool startsWith(const char* prefix) const
  {
    return text_.compare(pos_, std::char_traits<char>::length(prefix), prefix) == 0;
  }

  /// Skips to just after `terminator`; false when it never comes.
  bool skipPast(const char* terminator)
  {
    const std::size_t end = text_.find(terminator, pos_);
    if (end == std::string::npos)
      return false;
    moveTo(end + std::char_traits<char>::length(terminator));
    return true;
  }

  /// One markup construct starting at '<'.
  bool next()
  {
    if (startsWith("<!--"))
    {
      seen_node_ = true;
      return markupWithinBound("-->", [] { return std::string("a comment"); }) && skipPast("-->");
    }
    if (startsWith("<![CDATA["))
      return markupWithinBound("]]>", [this] { return "a CDATA section in " + openName(); }) && skipPast("]]>");
    if (startsWith("<?"))
      return markupWithinBound("?>", [] { return std::string("a processing instruction"); }) && declaration();
    if (startsWith("<!"))
    {
      seen_node_ = true;
      return markupWithinBound(">", [] { return std::string("a <! declaration"); }) && skipPast(">");
    }
    if (startsWith("</"))
      return endTag();
    return startTag();
  }

  bool declaration()
  {
    const std::size_t begin = pos_;
    const int line = line_;
    if (!skipPast("?>"))
      return false;
    // tinyxml2 accepts declarations only at the top, before any other node.
    if (seen_node_ || !open_.empty())
    {
      TinyXmlLeniency leniency;
      leniency.line = line;
      leniency.what =
          "XML declaration after " + std::string(open_.empty() ? "a comment or element" : "an element start");
      leniency.edit = XmlEdit{ begin, pos_ - begin, "" };
      scan_.leniencies.push_back(leniency);
    }
    return true;
  }

  bool endTag()
  {
    const std::size_t begin = pos_;
    if (!markupWithinBound(">", [] { return std::string("an end tag"); }) || !skipPast(">"))
      return false;
    seen_node_ = true;
    std::size_t name_begin = begin + 2;
    std::size_t name_end = name_begin;
    while (name_end < text_.size() && isNameChar(text_[name_end]))
      ++name_end;
    const std::string name = text_.substr(name_begin, name_end - name_begin);
    // Close up to the matching element (a mismatch is the parser's to report).
    while (!open_.empty())
    {
      XmlElementSpan& element = scan_.elements[std::size_t(open_.back())];
      open_.pop_back();
      element.content_end = begin;
      element.end = pos_;
      if (element.name == name)
        break;
    }
    return true;
  }

  bool startTag()
  {
    seen_node_ = true;
    XmlElementSpan element;
    element.begin = pos_;
    element.line = line_;
    element.parent = open_.empty() ? -1 : open_.back();
    std::size_t i = pos_ + 1;
    while (i < text_.size() && isNameChar(text_[i]))
      ++i;
    if (!withinBound(pos_ + 1, i, [] { return std::string("an element name"); }))
      return false;
    element.name = text_.substr(pos_ + 1, i - pos_ - 1);
    tag_ = element.name;
    if (element.name.empty())
    {
      moveTo(pos_ + 1);  // a lone '<': not markup we know
      return true;
    }
    if (scan_.elements.size() >= MAX_XML_ELEMENTS)
    {
      scan_.overrun = XmlOverrun{ line_,
                                  "element " + openTag() + ", one more than the " + std::to_string(MAX_XML_ELEMENTS) +
                                      " elements map_builder reads of one file",
                                  0 };
      return false;
    }
    if (int(open_.size()) >= MAX_XML_DEPTH)
    {
      scan_.overrun =
          XmlOverrun{ line_,
                      "element " + openTag() + ", nested " + std::to_string(open_.size() + 1) +
                          " levels deep, more than the " + std::to_string(MAX_XML_DEPTH) + " levels map_builder reads",
                      0 };
      return false;
    }
    moveTo(i);
    // Attributes.
    while (true)
    {
      while (pos_ < text_.size() && isSpace(text_[pos_]))
        moveTo(pos_ + 1);
      if (pos_ >= text_.size())
        return false;
      if (startsWith("/>"))
      {
        moveTo(pos_ + 2);
        element.content_begin = element.content_end = pos_;
        element.end = pos_;
        addElement(element, false);
        return true;
      }
      if (text_[pos_] == '>')
      {
        moveTo(pos_ + 1);
        element.content_begin = element.content_end = pos_;
        addElement(element, true);
        return true;
      }
      if (!attribute())
        return false;
    }
  }

  /// One attribute at pos_: name, '=', value.
  bool attribute()
  {
    const std::size_t name_begin = pos_;
    std::size_t name_end = pos_;
    while (name_end < text_.size() && !isSpace(text_[name_end]) && text_[name_end] != '=' && text_[name_end] != '>' &&
           text_.compare(name_end, 2, "/>") != 0)
      ++name_end;
    if (!withinBound(name_begin, name_end, [this] { return "an attribute name of " + openTag(); }))
      return false;
    moveTo(name_end);
    const std::string name = text_.substr(name_begin, pos_ - name_begin);
    while (pos_ < text_.size() && isSpace(text_[pos_]))
      moveTo(pos_ + 1);
    if (pos_ >= text_.size() || text_[pos_] != '=')
      return pos_ < text_.size() && name_begin != pos_;  // an attribute without value: the parser's to report
    moveTo(pos_ + 1);
    while (pos_ < text_.size() && isSpace(text_[pos_]))
      moveTo(pos_ + 1);
    if (pos_ >= text_.size())
      return false;
    const char quote = text_[pos_];
    const auto what = [this, &name] { return "the value of attribute '" + clipped(name) + "' of " + openTag(); };
    if (quote == '"' || quote == '\'')
    {
      const std::size_t close = text_.find(quote, pos_ + 1);
      if (!withinBound(pos_ + 1, close == std::string::npos ? text_.size() : close, what))
        return false;
      if (close == std::string::npos)
        return false;
      moveTo(close + 1);
      return true;
    }
    // TinyXML reads an unquoted value up to white space, '/' or '>', and refuses one with a quote in it.
    const std::size_t value_begin = pos_;
    bool has_quote = false;
    std::size_t value_end = pos_;
    while (value_end < text_.size() && !isSpace(text_[value_end]) && text_[value_end] != '/' && text_[value_end] != '>')
    {
      has_quote = has_quote || text_[value_end] == '"' || text_[value_end] == '\'';
      ++value_end;
    }
    if (!withinBound(value_begin, value_end, what))
      return false;
    moveTo(value_end);
    const std::string value = text_.substr(value_begin, pos_ - value_begin);
    if (!has_quote && !value.empty())
    {
      TinyXmlLeniency leniency;
      leniency.line = line_;
      leniency.what = "unquoted attribute value " + clipped(name) + "=" + clipped(value);
      leniency.edit = XmlEdit{ value_begin, value.size(), "\"" + value + "\"" };
      scan_.leniencies.push_back(leniency);
    }
    return true;
  }

  void addElement(const XmlElementSpan& element, bool open)
  {
    if (element.parent >= 0)
      scan_.elements[std::size_t(element.parent)].has_children = true;
    scan_.elements.push_back(element);
    if (open)
      open_.push_back(int(scan_.elements.size() - 1));
  }

  const std::string& text_;
  std::string tag_;  ///< the name of the start tag being read
  std::size_t pos_ = 0;
  int line_ = 1;
  bool seen_node_ = false;
  std::vector<int> open_;
  XmlScan scan_;
};

}  // namespace

XmlScan scanXml(const std::string& text)
{
  return Scanner(text).run();
}

bool readXmlFile(const std::string& path, std::string& text, std::uintmax_t& file_bytes)
{
  text.clear();
  std::error_code error;
  file_bytes = std::filesystem::file_size(path, error);
  std::ifstream in(path, std::ios::binary);
  if (error || !in)
    return false;
  // One byte more than the bound shows the file is larger (it may have grown since file_size()).
  const std::uintmax_t wanted = std::min<std::uintmax_t>(file_bytes, MAX_XML_FILE_BYTES) + 1;
  text.resize(std::size_t(wanted));
  in.read(&text[0], std::streamsize(wanted));
  text.resize(std::size_t(in.gcount()));
  if (in.bad())
  {
    text.clear();
    return false;
  }
  file_bytes = std::max<std::uintmax_t>(file_bytes, text.size());
  return true;
}

std::string xmlBoundFault(const XmlScan& scan, std::uintmax_t file_bytes)
{
  if (scan.overrun)
  {
    const XmlOverrun& overrun = *scan.overrun;
    const std::string fault = "line " + std::to_string(overrun.line) + ": " + overrun.what;
    if (overrun.bytes == 0)
      return fault;
    return fault + " is " + (overrun.to_end ? "at least " : "") + std::to_string(overrun.bytes) +
           " bytes, over the 1 MiB (" + std::to_string(MAX_XML_VALUE_BYTES) +
           " bytes) that map_builder reads of one XML value" +
           (file_bytes > MAX_XML_FILE_BYTES ? " (the file is " + std::to_string(file_bytes) + " bytes)" : "");
  }
  if (file_bytes > MAX_XML_FILE_BYTES)
    return "the file is " + std::to_string(file_bytes) + " bytes, over the 64 MiB (" +
           std::to_string(MAX_XML_FILE_BYTES) + " bytes) that map_builder reads of one XML file";
  return "";
}

/// The attributes of an element's start tag, name -> value; nullopt when the tag is not plain `name="value"` pairs.
std::optional<std::map<std::string, std::string>> xmlAttributes(const std::string& text, const XmlElementSpan& element)
{
  std::map<std::string, std::string> found;
  std::size_t at = element.begin + 1 + element.name.size();
  while (at < text.size())
  {
    while (at < text.size() && std::isspace(static_cast<unsigned char>(text[at])))
      ++at;
    if (at >= text.size())
      return std::nullopt;
    if (text[at] == '>' || text.compare(at, 2, "/>") == 0)
      return found;
    const std::size_t name_begin = at;
    while (at < text.size() && (std::isalnum(static_cast<unsigned char>(text[at])) || text[at] == '_' ||
                                text[at] == ':' || text[at] == '-' || text[at] == '.'))
      ++at;
    const std::string name = text.substr(name_begin, at - name_begin);
    while (at < text.size() && std::isspace(static_cast<unsigned char>(text[at])))
      ++at;
    if (name.empty() || at >= text.size() || text[at] != '=')
      return std::nullopt;
    ++at;
    while (at < text.size() && std::isspace(static_cast<unsigned char>(text[at])))
      ++at;
    if (at >= text.size() || (text[at] != '"' && text[at] != '\''))
      return std::nullopt;
    const std::size_t close = text.find(text[at], at + 1);
    if (close == std::string::npos)
      return std::nullopt;
    found[name] = text.substr(at + 1, close - at - 1);
    at = close + 1;
  }
  return std::nullopt;
}

std::string elementPath(const XmlScan& scan, int index)
{
  std::string path;
  for (int e = index; e >= 0; e = scan.elements[std::size_t(e)].parent)
    path = scan.elements[std::size_t(e)].name + (path.empty() ? "" : "/" + path);
  return path;
}

std::string elementText(const std::string& text, const XmlElementSpan& element)
{
  std::string raw = text.substr(element.content_begin, element.content_end - element.content_begin);
  const std::size_t first = raw.find_first_not_of(" \t\r\n");
  if (first == std::string::npos)
    return "";
  raw = raw.substr(first, raw.find_last_not_of(" \t\r\n") - first + 1);
  static const std::pair<const char*, char> ENTITIES[] = {
    { "&lt;", '<' }, { "&gt;", '>' }, { "&quot;", '"' }, { "&apos;", '\'' }, { "&amp;", '&' }
  };
  std::string decoded;
  for (std::size_t i = 0; i < raw.size(); ++i)
  {
    bool replaced = false;
    if (raw[i] == '&')
      for (const auto& [entity, c] : ENTITIES)
        if (raw.compare(i, std::char_traits<char>::length(entity), entity) == 0)
        {
          decoded += c;
          i += std::char_traits<char>::length(entity) - 1;
          replaced = true;
          break;
        }
    if (!replaced)
      decoded += raw[i];
  }
  return decoded;
}

std::string applyXmlEdits(const std::string& text, std::vector<XmlEdit> edits)
{
  std::sort(edits.begin(), edits.end(), [](const XmlEdit& a, const XmlEdit& b) { return a.offset < b.offset; });
  std::string out;
  std::size_t done = 0;
  for (const XmlEdit& edit : edits)
  {
    if (edit.offset < done)
      continue;  // overlaps an earlier edit (an element dropped around another edit): the outer one wins
    out.append(text, done, edit.offset - done);
    out += edit.replacement;
    out.append(
        std::size_t(std::count(text.begin() + long(edit.offset), text.begin() + long(edit.offset + edit.length), '\n')),
        '\n');
    done = edit.offset + edit.length;
  }
  out.append(text, done, std::string::npos);
  return out;
}

}  // namespace detail
}  // namespace map_builder::core
