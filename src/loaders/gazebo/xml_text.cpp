// A small XML scanner (see xml_text.h). Rules for the leniencies follow TinyXML 2.6's
// TiXmlAttribute::Parse() (unquoted values) and TiXmlNode::Identify() (declarations anywhere), and
// tinyxml2 9's XMLNode::ParseDeep() (declarations only before any other node).

#include "loaders/gazebo/internal/xml_text.h"

#include <algorithm>
#include <cctype>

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
      if (lt == std::string::npos)
        break;
      moveTo(lt);
      if (!next())
      {
        scan_.complete = false;
        return scan_;
      }
    }
    scan_.complete = open_.empty();
    return scan_;
  }

private:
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
      return skipPast("-->");
    }
    if (startsWith("<![CDATA["))
      return skipPast("]]>");
    if (startsWith("<?"))
      return declaration();
    if (startsWith("<!"))
    {
      seen_node_ = true;
      return skipPast(">");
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
    if (!skipPast(">"))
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
    element.name = text_.substr(pos_ + 1, i - pos_ - 1);
    if (element.name.empty())
    {
      moveTo(pos_ + 1);  // a lone '<': not markup we know
      return true;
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
    while (pos_ < text_.size() && !isSpace(text_[pos_]) && text_[pos_] != '=' && text_[pos_] != '>' &&
           !startsWith("/>"))
      moveTo(pos_ + 1);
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
    if (quote == '"' || quote == '\'')
    {
      const std::size_t close = text_.find(quote, pos_ + 1);
      if (close == std::string::npos)
        return false;
      moveTo(close + 1);
      return true;
    }
    // TinyXML reads an unquoted value up to white space, '/' or '>', and refuses one with a quote in it.
    const std::size_t value_begin = pos_;
    bool has_quote = false;
    while (pos_ < text_.size() && !isSpace(text_[pos_]) && text_[pos_] != '/' && text_[pos_] != '>')
    {
      has_quote = has_quote || text_[pos_] == '"' || text_[pos_] == '\'';
      moveTo(pos_ + 1);
    }
    const std::string value = text_.substr(value_begin, pos_ - value_begin);
    if (!has_quote && !value.empty())
    {
      TinyXmlLeniency leniency;
      leniency.line = line_;
      leniency.what = "unquoted attribute value " + name + "=" + value;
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
