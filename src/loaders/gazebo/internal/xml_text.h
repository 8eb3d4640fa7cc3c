#pragma once

// Private to src/loaders: a small XML scanner for the SDF files sdformat is about to read. It finds
// what Gazebo 11's TinyXML reader accepts and sdformat 12's tinyxml2 refuses, the elements with
// their lines (to drop one, or to point an <include> elsewhere), and applies such edits keeping
// every line where it was, so that sdformat's line numbers still name the user's file.

#include <cstddef>
#include <string>
#include <vector>

namespace map_builder::core
{
namespace detail
{
/// One element of a scanned file: its name, parent, first line and byte spans.
struct XmlElementSpan
{
  std::string name;
  int parent = -1;                ///< index in XmlScan::elements, -1 at the top
  int line = 0;                   ///< line of its '<' (1-based), as tinyxml2 reports it
  std::size_t begin = 0;          ///< offset of '<'
  std::size_t end = 0;            ///< offset just after its end tag (or '/>')
  std::size_t content_begin = 0;  ///< just after the start tag's '>'
  std::size_t content_end = 0;    ///< offset of the end tag's '<' (== content_begin when empty)
  bool has_children = false;
};

/// A replacement of `length` bytes at `offset`.
struct XmlEdit
{
  std::size_t offset = 0;
  std::size_t length = 0;
  std::string replacement;
};

/// Something Gazebo 11's TinyXML reads and tinyxml2 refuses, with the edit that makes tinyxml2 read it the same way.
struct TinyXmlLeniency
{
  int line = 0;
  std::string what;  ///< e.g. "unquoted attribute value name=blade1_visual"
  XmlEdit edit;
};

struct XmlScan
{
  std::vector<XmlElementSpan> elements;
  std::vector<TinyXmlLeniency> leniencies;
  /// False when the text ended inside a tag, comment or element (the parser will say what is wrong).
  bool complete = true;
};

/**
 * Scans `text`. Two TinyXML leniencies are recorded with their edits, the ones Gazebo 11 model
 * files rely on:
 * - an XML declaration (any `<?...?>`) after a comment or inside an element: TinyXML takes it as
 *   a declaration node, tinyxml2 refuses it (XML_ERROR_PARSING_DECLARATION); the edit removes it;
 * - an unquoted attribute value: TinyXML reads it up to white space, '/' or '>' (and refuses it
 *   if it holds a quote), tinyxml2 refuses it (XML_ERROR_PARSING_ATTRIBUTE); the edit quotes it.
 * Never throws; malformed input ends the scan early.
 */
XmlScan scanXml(const std::string& text);

/// The names from the top element down to element `index`, joined by '/' ("sdf/model/link/collision").
std::string elementPath(const XmlScan& scan, int index);

/// The content of a leaf element with surrounding white space trimmed and the five predefined entities decoded.
std::string elementText(const std::string& text, const XmlElementSpan& element);

/**
 * Applies non-overlapping edits. Every line end the replaced text held is kept (appended to the
 * replacement), so the lines after an edit keep their numbers.
 */
std::string applyXmlEdits(const std::string& text, std::vector<XmlEdit> edits);

}  // namespace detail
}  // namespace map_builder::core
