// VRML97 back end of loadModel(): Coin3D parses the file (PROTO, EXTERNPROTO, Inline, DEF/USE)
// and tessellates every shape; a callback action collects the triangles in world space.

#include "loaders_internal.h"

#include <Inventor/SoDB.h>
#include <Inventor/SoInput.h>
#include <Inventor/SoPrimitiveVertex.h>
#include <Inventor/SbString.h>
#include <Inventor/actions/SoCallbackAction.h>
#include <Inventor/actions/SoSearchAction.h>
#include <Inventor/errors/SoDebugError.h>
#include <Inventor/errors/SoMemoryError.h>
#include <Inventor/errors/SoReadError.h>
#include <Inventor/lists/SbStringList.h>
#include <Inventor/lists/SoPathList.h>
#include <Inventor/nodes/SoComplexity.h>
#include <Inventor/nodes/SoSeparator.h>
#include <Inventor/nodes/SoShape.h>
#include <Inventor/SoPath.h>
#include <Inventor/VRMLnodes/SoVRMLGroup.h>
#include <Inventor/VRMLnodes/SoVRMLInline.h>

#include <cstdlib>
#include <mutex>
#include <string>
#include <vector>

namespace map_builder::core
{
namespace detail
{
namespace
{
/**
 * Coin's tessellation complexity for round primitives, in OBJECT_SPACE so that no viewport enters
 * and a model always gives the same triangles. At 0.5 (Coin's default value) Coin 4 makes
 * - Cylinder: 20 sides (a vertex every 18 deg, starting on the -z axis), 40 side + 2 x 18 cap
 *   triangles = 76; the polygon is inscribed, so its radial error is r (1 - cos 9 deg) = 1.2 % r;
 * - Cone: the same 20-gon, 20 side + 18 bottom triangles = 38;
 * - Sphere: 15 slices (24 deg) x 15 stacks (poles on the y axis, 13 rings 180/14 deg apart),
 *   2 * 15 * 13 = 390 triangles; the largest radial error is r (1 - cos 12 deg) = 2.2 % r.
 */
constexpr float VRML_COMPLEXITY = 0.5f;

// Coin keeps its scene database, search directories and error handlers in globals, so every use
// of it in this process goes through this lock.
std::mutex& coinMutex()
{
  static std::mutex mutex;
  return mutex;
}

/// Routes Coin's error and warning posts into a string for the duration of one load, so nothing
/// reaches stderr and the reason ends up in the thrown message; restores the previous handlers.
class CoinErrorCapture
{
public:
  CoinErrorCapture()
    : error_cb_(SoError::getHandlerCallback())
    , error_data_(SoError::getHandlerData())
    , read_cb_(SoReadError::getHandlerCallback())
    , read_data_(SoReadError::getHandlerData())
    , debug_cb_(SoDebugError::getHandlerCallback())
    , debug_data_(SoDebugError::getHandlerData())
    , memory_cb_(SoMemoryError::getHandlerCallback())
    , memory_data_(SoMemoryError::getHandlerData())
  {
    SoError::setHandlerCallback(&CoinErrorCapture::collect, this);
    SoReadError::setHandlerCallback(&CoinErrorCapture::collect, this);
    SoDebugError::setHandlerCallback(&CoinErrorCapture::collect, this);
    SoMemoryError::setHandlerCallback(&CoinErrorCapture::collect, this);
  }

  ~CoinErrorCapture()
  {
    SoError::setHandlerCallback(error_cb_, error_data_);
    SoReadError::setHandlerCallback(read_cb_, read_data_);
    SoDebugError::setHandlerCallback(debug_cb_, debug_data_);
    SoMemoryError::setHandlerCallback(memory_cb_, memory_data_);
  }

  CoinErrorCapture(const CoinErrorCapture&) = delete;
  CoinErrorCapture& operator=(const CoinErrorCapture&) = delete;

  /// Everything Coin posted, joined on one line; empty when it said nothing.
  std::string text() const
  {
    std::string joined;
    for (const std::string& message : messages_)
    {
      joined += (joined.empty() ? "" : "; ") + message;
    }
    return joined;
  }

private:
  static void collect(const SoError* error, void* data)
  {
    auto* self = static_cast<CoinErrorCapture*>(data);
    // Coin's messages span several lines and indent with tabs; a thrown message stays on one line.
    std::string message;
    for (const char* c = error->getDebugString().getString(); *c != '\0'; ++c)
    {
      const bool space = *c == ' ' || *c == '\t' || *c == '\n' || *c == '\r';
      if (!space)
      {
        message += *c;
      }
      else if (!message.empty() && message.back() != ' ')
      {
        message += ' ';
      }
    }
    while (!message.empty() && message.back() == ' ')
    {
      message.pop_back();
    }
    // A garbled file can make the parser post once per token; keep the first few.
    if (self->messages_.size() < 5)
    {
      self->messages_.push_back(message);
    }
  }

  SoErrorCB* error_cb_;
  void* error_data_;
  SoErrorCB* read_cb_;
  void* read_data_;
  SoErrorCB* debug_cb_;
  void* debug_data_;
  SoErrorCB* memory_cb_;
  void* memory_data_;
  std::vector<std::string> messages_;
};

/**
 * Sets Coin's global reading state for one load and puts it back afterwards: Inline children are
 * read while parsing (as SoFile does) instead of waiting for a browser to fetch them, and the
 * search directories, to which openFile()/pushFile() prepend each file's folder (that is how
 * relative Inline URLs resolve), are restored.
 */
class CoinReadState
{
public:
  CoinReadState() : read_inline_as_file_(SoVRMLInline::getReadAsSoFile())
  {
    SoVRMLInline::setReadAsSoFile(TRUE);
    const SbStringList& dirs = SoInput::getDirectories();
    for (int i = 0; i < dirs.getLength(); ++i)
    {
      saved_.emplace_back(dirs[i]->getString());
    }
  }

  ~CoinReadState()
  {
    SoVRMLInline::setReadAsSoFile(read_inline_as_file_);
    SoInput::clearDirectories();
    for (const std::string& dir : saved_)
    {
      SoInput::addDirectoryLast(dir.c_str());
    }
  }

  CoinReadState(const CoinReadState&) = delete;
  CoinReadState& operator=(const CoinReadState&) = delete;

private:
  SbBool read_inline_as_file_;
  std::vector<std::string> saved_;
};

/// Owns one reference to a Coin node.
class NodeRef
{
public:
  explicit NodeRef(SoNode* node) : node_(node)
  {
    if (node_)
    {
      node_->ref();
    }
  }
  ~NodeRef()
  {
    if (node_)
    {
      node_->unref();
    }
  }
  NodeRef(const NodeRef&) = delete;
  NodeRef& operator=(const NodeRef&) = delete;

private:
  SoNode* node_;
};

void collectTriangle(void* data, SoCallbackAction* action, const SoPrimitiveVertex* v1, const SoPrimitiveVertex* v2,
                     const SoPrimitiveVertex* v3)
{
  auto* mesh = static_cast<TriangleMesh*>(data);
  // Coin hands over object-space vertices and a row-vector model matrix (p' = p * M).
  const SbMatrix& m = action->getModelMatrix();
  const SoPrimitiveVertex* vertices[3] = {v1, v2, v3};
  Triangle triangle;
  for (int v = 0; v < 3; ++v)
  {
    const SbVec3f& p = vertices[v]->getPoint();
    for (int axis = 0; axis < 3; ++axis)
    {
      triangle[v][axis] = static_cast<double>(p[0]) * m[0][axis] + static_cast<double>(p[1]) * m[1][axis] +
                          static_cast<double>(p[2]) * m[2][axis] + m[3][axis];
    }
  }
  mesh->triangles.push_back(triangle);
}

/// The URL of the first Inline whose file Coin could not read, or "" when all were read.
std::string firstUnreadInline(SoNode* root)
{
  SoSearchAction search;
  search.setType(SoVRMLInline::getClassTypeId());
  search.setInterest(SoSearchAction::ALL);
  search.setSearchingAll(TRUE);
  search.apply(root);
  const SoPathList& paths = search.getPaths();
  for (int i = 0; i < paths.getLength(); ++i)
  {
    auto* inline_node = static_cast<SoVRMLInline*>(paths[i]->getTail());
    if (inline_node->url.getNum() > 0 && inline_node->getChildData() == nullptr)
    {
      return inline_node->url[0].getString();
    }
  }
  return "";
}

std::string withCoinDetail(const std::string& reason, const CoinErrorCapture& capture)
{
  const std::string detail = capture.text();
  return detail.empty() ? reason : reason + " (Coin3D: " + detail + ")";
}

}  // namespace

TriangleMesh loadVrml(const std::string& path, std::string& format)
{
  std::lock_guard<std::mutex> lock(coinMutex());
  if (!SoDB::isInitialized())
  {
    SoDB::init();
    // Coin frees its type system and global fields only in SoDB::finish(); without it, leak
    // checkers report Coin's globals at exit. No Coin node outlives a load, so this is safe.
    std::atexit([] { SoDB::finish(); });
  }
  CoinErrorCapture capture;
  CoinReadState read_state;

  SoVRMLGroup* vrml_root = nullptr;
  {
    SoInput input;
    if (!input.openFile(path.c_str(), TRUE))
    {
      throw modelLoadError(path, withCoinDetail("Coin3D cannot open the file", capture));
    }
    if (!input.isValidFile())
    {
      throw modelLoadError(path,
                           withCoinDetail("not a VRML file (no valid header such as \"#VRML V2.0 utf8\")", capture));
    }
    vrml_root = SoDB::readAllVRML(&input);
    if (vrml_root == nullptr)
    {
      throw modelLoadError(path, withCoinDetail("cannot parse the VRML", capture));
    }
  }

  auto* root = new SoSeparator;
  NodeRef root_ref(root);
  auto* complexity = new SoComplexity;
  complexity->type = SoComplexity::OBJECT_SPACE;
  complexity->value = VRML_COMPLEXITY;
  root->addChild(complexity);
  root->addChild(vrml_root);

  const std::string unread = firstUnreadInline(root);
  if (!unread.empty())
  {
    throw modelLoadError(path, withCoinDetail("cannot read the Inline url \"" + unread +
                                                  "\" (resolved relative to the including file)",
                                              capture));
  }

  TriangleMesh mesh;
  SoCallbackAction action;
  action.addTriangleCallback(SoShape::getClassTypeId(), &collectTriangle, &mesh);
  action.apply(root);

  format = "VRML97 (Coin3D)";
  return mesh;
}

}  // namespace detail
}  // namespace map_builder::core