// VRML97 back end of loadModel(): Coin3D parses the file (PROTO, EXTERNPROTO, Inline, DEF/USE)
// and tessellates every shape; a callback action collects the triangles in world space.

#include <Inventor/SbString.h>
#include <Inventor/SoDB.h>
#include <Inventor/SoInput.h>
#include <Inventor/SoPath.h>
#include <Inventor/SoPrimitiveVertex.h>
#include <Inventor/VRMLnodes/SoVRMLGroup.h>
#include <Inventor/VRMLnodes/SoVRMLInline.h>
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
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include "loaders/internal/load_inputs.h"
#include "loaders/internal/loaders_internal.h"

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
 * Sets Coin's global reading state for one load and puts it back afterwards: Inline nodes are
 * only parsed, not read (readInlines() reads them, guarded), and the search directories, to
 * which openFile()/pushFile() prepend each file's folder, are restored.
 */
class CoinReadState
{
public:
  CoinReadState() : read_inline_as_file_(SoVRMLInline::getReadAsSoFile())
  {
    // Coin would read an Inline'd file in the middle of parsing, and again with a fresh, unguarded
    // SoInput whenever a url field changes (PROTO instancing does that), so a file that Inlines
    // itself from inside a PROTO recursed until the stack overflowed.
    SoVRMLInline::setReadAsSoFile(FALSE);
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

  const std::vector<std::string>& savedDirectories() const { return saved_; }

private:
  SbBool read_inline_as_file_;
  std::vector<std::string> saved_;
};

std::string canonicalName(const std::string& name)
{
  std::error_code error;
  const std::filesystem::path canonical = std::filesystem::weakly_canonical(name, error);
  return error ? name : canonical.string();
}

/**
 * The files being read in one load, outermost first, and what may not be read next: a file that
 * includes itself, directly or through others (Coin would recurse until the stack overflows), a
 * FIFO or device such as /dev/zero (Coin would read forever), and runaway nesting or counts.
 */
struct ReadGuard
{
  static constexpr std::size_t MAX_NESTING = 32;
  static constexpr std::size_t MAX_FILES = 10000;

  std::vector<std::string> open_files;  ///< canonical names, the model file first
  std::size_t files_read = 0;           ///< Inline and EXTERNPROTO files read so far

  /// Why `path` must not be read now, or "" when it may.
  std::string refusal(const std::string& path) const
  {
    struct stat info;
    if (::stat(path.c_str(), &info) == 0 && !S_ISREG(info.st_mode))
    {
      return "it is not a regular file";
    }
    const std::string name = canonicalName(path);
    if (std::find(open_files.begin(), open_files.end(), name) != open_files.end())
    {
      std::string chain;
      for (const std::string& file : open_files)
      {
        chain += file + " -> ";
      }
      return "it is already being read (an Inline/EXTERNPROTO cycle: " + chain + name + ")";
    }
    if (open_files.size() >= MAX_NESTING)
    {
      return "Inline/EXTERNPROTO files nested more than " + std::to_string(MAX_NESTING) + " deep";
    }
    if (files_read >= MAX_FILES)
    {
      return "more than " + std::to_string(MAX_FILES) + " Inline/EXTERNPROTO files in one model";
    }
    return "";
  }
};

/**
 * An SoInput whose files take part in a ReadGuard. Coin opens each EXTERNPROTO file through
 * pushFile() and closes it through popFile(); a refusal is posted as a read error, so the
 * EXTERNPROTO stays undefined and the parse fails naming the file.
 */
class GuardedInput : public SoInput
{
public:
  explicit GuardedInput(ReadGuard& guard) : guard_(guard) {}

  ~GuardedInput() override { guard_.open_files.resize(guard_.open_files.size() - entries_); }

  GuardedInput(const GuardedInput&) = delete;
  GuardedInput& operator=(const GuardedInput&) = delete;

  SbBool openFile(const char* file_name, SbBool ok_if_not_found = FALSE) override
  {
    if (!SoInput::openFile(file_name, ok_if_not_found))
    {
      return FALSE;
    }
    guard_.open_files.push_back(canonicalName(getCurFileName()));
    recordFileRead(getCurFileName());
    ++entries_;
    return TRUE;
  }

  SbBool pushFile(const char* file_name) override
  {
    // The file Coin's own pushFile() will open: the first match in its search directories.
    const SbString found = SoInput::searchForFile(file_name, SoInput::getDirectories(), SbStringList());
    if (found.getLength() > 0)
    {
      const std::string reason = guard_.refusal(found.getString());
      if (!reason.empty())
      {
        SoReadError::post(this, "refused to read \"%s\": %s", file_name, reason.c_str());
        return FALSE;
      }
    }
    if (!SoInput::pushFile(file_name))
    {
      return FALSE;
    }
    guard_.open_files.push_back(canonicalName(getCurFileName()));
    recordFileRead(getCurFileName());  // an EXTERNPROTO file
    ++guard_.files_read;
    ++entries_;
    return TRUE;
  }

protected:
  SbBool popFile() override
  {
    const SbBool popped = SoInput::popFile();
    if (popped && entries_ > 1)
    {
      guard_.open_files.pop_back();
      --entries_;
    }
    return popped;
  }

private:
  ReadGuard& guard_;
  std::size_t entries_ = 0;  ///< this input's files in guard_.open_files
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
  const SoPrimitiveVertex* vertices[3] = { v1, v2, v3 };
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

std::string withCoinDetail(const std::string& reason, const CoinErrorCapture& capture)
{
  const std::string detail = capture.text();
  return detail.empty() ? reason : reason + " (Coin3D: " + detail + ")";
}

/// The file an Inline url names: relative to the including file's folder, else to the folders
/// of the files that include it, else along Coin's search directories (Coin's own order).
std::string findInlineFile(const std::string& url, const ReadGuard& guard, const std::vector<std::string>& coin_dirs)
{
  namespace fs = std::filesystem;
  // Every candidate is recorded for the load cache: one that is missing must stay missing.
  auto exists = [](const fs::path& candidate)
  {
    recordFileRead(candidate.string());
    std::error_code error;
    return fs::exists(candidate, error);
  };
  if (fs::path(url).is_absolute())
  {
    return exists(url) ? url : "";
  }
  for (auto file = guard.open_files.rbegin(); file != guard.open_files.rend(); ++file)
  {
    const fs::path candidate = fs::path(*file).parent_path() / url;
    if (exists(candidate))
    {
      return candidate.string();
    }
  }
  for (const std::string& dir : coin_dirs)
  {
    const fs::path candidate = dir.empty() ? fs::path(url) : fs::path(dir) / url;
    if (exists(candidate))
    {
      return candidate.string();
    }
  }
  return "";
}

/**
 * The chain of a PROTO whose body instantiates itself, directly or through other PROTOs of the
 * same file ("A -> B -> A"), or "" if there is none. Coin3D expands such a PROTO until the stack
 * overflows, so the text is checked first: comments and strings are skipped, a PROTO's body is
 * its brace-matched `{...}` after the interface `[...]`, and a node use is a name followed by `{`.
 */
std::string recursiveProtoChain(const std::string& text)
{
  std::vector<std::string> tokens;  // names and the brackets, in order
  for (std::size_t i = 0; i < text.size();)
  {
    const char c = text[i];
    if (c == '#')
      i = std::min(text.find('\n', i), text.size());
    else if (c == '"')
    {
      for (++i; i < text.size() && text[i] != '"'; ++i)
        if (text[i] == '\\')
          ++i;
      ++i;
    }
    else if (c == '{' || c == '}' || c == '[' || c == ']')
    {
      tokens.emplace_back(1, c);
      ++i;
    }
    else if (std::isalpha(static_cast<unsigned char>(c)) || c == '_')
    {
      const std::size_t start = i;
      while (i < text.size() && (std::isalnum(static_cast<unsigned char>(text[i])) || text[i] == '_' || text[i] == '-'))
        ++i;
      tokens.push_back(text.substr(start, i - start));
    }
    else
      ++i;
  }
  // PROTO name [ interface ] { body }: the node types each body uses.
  std::map<std::string, std::set<std::string>> uses;
  for (std::size_t t = 0; t + 2 < tokens.size(); ++t)
  {
    if (tokens[t] != "PROTO" || tokens[t + 2] != "[")
      continue;
    const std::string& name = tokens[t + 1];
    std::size_t b = t + 3;
    for (int depth = 1; b < tokens.size() && depth > 0; ++b)
      depth += tokens[b] == "[" ? 1 : (tokens[b] == "]" ? -1 : 0);
    if (b >= tokens.size() || tokens[b] != "{")
      continue;
    std::set<std::string>& body = uses[name];
    for (int depth = 1; ++b < tokens.size() && depth > 0;)
    {
      if (tokens[b] == "{" || tokens[b] == "}")
        depth += tokens[b] == "{" ? 1 : -1;
      else if (b + 1 < tokens.size() && tokens[b + 1] == "{")
        body.insert(tokens[b]);
    }
  }
  // Depth-first search for a cycle among the PROTOs.
  std::map<std::string, int> state;  // 1 on the path, 2 done
  std::vector<std::string> path;
  std::function<bool(const std::string&)> visit = [&](const std::string& name)
  {
    state[name] = 1;
    path.push_back(name);
    for (const std::string& used : uses[name])
    {
      if (!uses.count(used))
        continue;
      if (state[used] == 1)
      {
        path.push_back(used);
        return true;
      }
      if (state[used] == 0 && visit(used))
        return true;
    }
    path.pop_back();
    state[name] = 2;
    return false;
  };
  for (const auto& proto : uses)
    if (state[proto.first] == 0 && visit(proto.first))
    {
      const auto first = std::find(path.begin(), path.end(), path.back());
      std::string chain;
      for (auto it = first; it != path.end(); ++it)
        chain += (chain.empty() ? "" : " -> ") + *it;
      return chain;
    }
  return "";
}

/// Parses one VRML file (its Inlines unread). Throws the load error of `model_path`, `context` first.
SoVRMLGroup* parseVrmlFile(const std::string& file, ReadGuard& guard, const std::string& model_path,
                           const std::string& context, const CoinErrorCapture& capture)
{
  GuardedInput input(guard);
  if (!input.openFile(file.c_str(), TRUE))
  {
    throw modelLoadError(model_path, withCoinDetail(context + "Coin3D cannot open the file", capture));
  }
  if (!input.isValidFile())
  {
    throw modelLoadError(model_path, withCoinDetail(context + "not a VRML file (no valid header such as "
                                                              "\"#VRML V2.0 utf8\")",
                                                    capture));
  }
  {
    std::ifstream in(file, std::ios::binary);
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const std::string chain = recursiveProtoChain(text);
    if (!chain.empty())
      throw modelLoadError(model_path, context + "PROTO " + chain + " instantiates itself");
  }
  SoVRMLGroup* root = SoDB::readAllVRML(&input);
  if (root == nullptr)
  {
    throw modelLoadError(model_path, withCoinDetail(context + "cannot parse the VRML", capture));
  }
  return root;
}

/// Reads the file of every Inline in `node` (parsed from `file`) and, depth first, theirs.
void readInlines(SoNode* node, const std::string& file, ReadGuard& guard, const std::vector<std::string>& coin_dirs,
                 const std::string& model_path, const CoinErrorCapture& capture)
{
  guard.open_files.push_back(canonicalName(file));
  SoSearchAction search;
  search.setType(SoVRMLInline::getClassTypeId());
  search.setInterest(SoSearchAction::ALL);
  search.setSearchingAll(TRUE);
  search.apply(node);
  // Own the Inline nodes: reading their children must not free them from under the path list.
  std::vector<SoVRMLInline*> inlines;
  for (int i = 0; i < search.getPaths().getLength(); ++i)
  {
    inlines.push_back(static_cast<SoVRMLInline*>(search.getPaths()[i]->getTail()));
  }
  search.reset();
  for (SoVRMLInline* inline_node : inlines)
  {
    // A USE'd Inline is found once per use but read once.
    if (inline_node->url.getNum() == 0 || inline_node->getChildData() != nullptr)
    {
      continue;
    }
    const std::string url = inline_node->url[0].getString();
    const std::string context =
        "cannot read the Inline url \"" + url + "\" (resolved relative to the including file " + file + "): ";
    const std::string found = findInlineFile(url, guard, coin_dirs);
    if (found.empty())
    {
      throw modelLoadError(model_path, withCoinDetail(context + "no such file", capture));
    }
    const std::string reason = guard.refusal(found);
    if (!reason.empty())
    {
      throw modelLoadError(model_path, withCoinDetail(context + reason, capture));
    }
    ++guard.files_read;
    SoVRMLGroup* child = parseVrmlFile(found, guard, model_path, context, capture);
    NodeRef child_ref(child);
    inline_node->setChildData(child);
    readInlines(child, found, guard, coin_dirs, model_path, capture);
  }
  guard.open_files.pop_back();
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

  ReadGuard guard;
  SoVRMLGroup* vrml_root = parseVrmlFile(path, guard, path, "", capture);
  auto* root = new SoSeparator;
  NodeRef root_ref(root);
  auto* complexity = new SoComplexity;
  complexity->type = SoComplexity::OBJECT_SPACE;
  complexity->value = VRML_COMPLEXITY;
  root->addChild(complexity);
  root->addChild(vrml_root);
  readInlines(vrml_root, path, guard, read_state.savedDirectories(), path, capture);

  TriangleMesh mesh;
  SoCallbackAction action;
  action.addTriangleCallback(SoShape::getClassTypeId(), &collectTriangle, &mesh);
  action.apply(root);

  format = "VRML97 (Coin3D)";
  return mesh;
}

}  // namespace detail
}  // namespace map_builder::core
