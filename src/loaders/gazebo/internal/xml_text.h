#pragma once

// Private to src/loaders: a small XML scanner for the SDF files sdformat is about to read (and
// the URDF files urdfdom is). It finds what Gazebo 11's TinyXML reader accepts and sdformat 12's
// tinyxml2 refuses, the elements with their lines (to drop one, or to point an <include>
// elsewhere), and applies such edits keeping every line where it was, so that sdformat's line
// numbers still name the user's file. It is iterative and checks the bounds below as it goes, so
// it is what reads a hostile file first.

#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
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

/**
 * Bounds of every XML file map_builder hands to a parser (sdformat's tinyxml2, urdfdom's TinyXML),
 * checked by the scan before the parser reads it (doc/gazebo_worlds.md, "Limits"). The largest
 * files of the AWS RoboMaker worlds are 125 kB with 5423 elements, values of 116 bytes and 9
 * levels; beyond these bounds a file is a generated or damaged one, which the parsers would read
 * into gigabytes (tinyxml2 and TinyXML copy every value, sdformat an element description per
 * element) or, nested deeply, overflow the stack (TinyXML recurses per level, without a bound).
 */
/// Largest XML file read [bytes]: 64 MiB.
constexpr std::uintmax_t MAX_XML_FILE_BYTES = std::uintmax_t(64) << 20;
/// Longest element text, attribute value, name, comment or other markup [bytes]: 1 MiB.
constexpr std::size_t MAX_XML_VALUE_BYTES = std::size_t(1) << 20;
/// Most elements in one file.
constexpr std::size_t MAX_XML_ELEMENTS = 1000000;
/// Deepest element nesting (the root element is level 1): the deepest tinyxml2 9 reads (its
/// TINYXML2_MAX_ELEMENT_DEPTH of 100 counts the document and one level more), so that an SDF
/// file tinyxml2 reads is never refused for it.
constexpr int MAX_XML_DEPTH = 98;

/// The first place where a scanned text breaks one of the bounds above; the scan stops there.
struct XmlOverrun
{
  int line = 0;  ///< where the value, or the element, starts
  std::string
      what;  ///< e.g. "the text of <pose>", "the value of attribute 'name' of <model>", "the 1000001st element <a>"
  std::size_t bytes = 0;  ///< the value's size (to the end of the text when it never ends); 0 for a count or depth
  bool to_end = false;    ///< the value runs to the end of the text scanned
};

struct XmlScan
{
  std::vector<XmlElementSpan> elements;
  std::vector<TinyXmlLeniency> leniencies;
  /// False when the text ended inside a tag, comment or element (the parser will say what is wrong).
  bool complete = true;
  /// Set when the text breaks MAX_XML_VALUE_BYTES, MAX_XML_ELEMENTS or MAX_XML_DEPTH; then `complete` is false.
  std::optional<XmlOverrun> overrun;
};

/**
 * Scans `text`. Two TinyXML leniencies are recorded with their edits, the ones Gazebo 11 model
 * files rely on:
 * - an XML declaration (any `<?...?>`) after a comment or inside an element: TinyXML takes it as
 *   a declaration node, tinyxml2 refuses it (XML_ERROR_PARSING_DECLARATION); the edit removes it;
 * - an unquoted attribute value: TinyXML reads it up to white space, '/' or '>' (and refuses it
 *   if it holds a quote), tinyxml2 refuses it (XML_ERROR_PARSING_ATTRIBUTE); the edit quotes it.
 * Never throws; malformed input ends the scan early, and so does the first bound broken (`overrun`).
 */
XmlScan scanXml(const std::string& text);

/**
 * Reads the XML file `path` for a parser: at most MAX_XML_FILE_BYTES of it (and one more byte, to
 * know it is larger) into `text`; `file_bytes` receives the file's size. False when it cannot be
 * read (then `text` is empty).
 */
bool readXmlFile(const std::string& path, std::string& text, std::uintmax_t& file_bytes);

/**
 * Why a file of `file_bytes` bytes whose first bytes `scan` covers breaks the bounds above, in
 * the form "line 12: the text of <pose> is 2097152 bytes, over the 1 MiB (1048576 bytes) that
 * map_builder reads of one XML value"; "" when it keeps them. A value is never quoted.
 */
std::string xmlBoundFault(const XmlScan& scan, std::uintmax_t file_bytes);

/// The attributes of an element's start tag, name -> value as written (entities not decoded);
/// nullopt when the tag is not plain `name="value"` pairs.
std::optional<std::map<std::string, std::string>> xmlAttributes(const std::string& text, const XmlElementSpan& element);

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
