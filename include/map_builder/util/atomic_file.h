#pragma once

// The one atomic file writer: under every map file, the probability archive and the load cache.

#include <cstddef>
#include <functional>
#include <string>

#include "map_builder/util/errors.h"

namespace map_builder::core
{
/// A step of an AtomicFile that failed, with errno, for the caller to word in its own messages.
class AtomicFileError : public MapBuilderError
{
public:
  enum class Step
  {
    CREATE_TEMPORARY,  ///< file(): the folder (replacing) or the temporary name tried (creating)
    WRITE,             ///< file(): the temporary file, "" when it is unnamed
    SYNC,              ///< likewise
    CLOSE,             ///< likewise
    RENAME,            ///< file(): the final name
    LINK,              ///< likewise
    SYNC_DIRECTORY,    ///< file(): the folder
  };
  AtomicFileError(Step step, const std::string& file, int error);
  Step step() const { return step_; }
  const std::string& file() const { return file_; }
  int error() const { return error_; }

private:
  Step step_;
  std::string file_;
  int error_;
};

/**
 * A file that appears whole or not at all. Its bytes go to a temporary file in the folder of its
 * final name; publishing syncs them to disk before the file gets its name, so a crash at any point
 * leaves either the complete file or nothing under that name. Destroyed unpublished (an exception
 * part-way), it removes its temporary file. Every failure throws AtomicFileError.
 */
class AtomicFile
{
public:
  /**
   * A file that will replace `path` (publishReplacing()): a temporary `.<name>.XXXXXX` beside it,
   * mode 0644 once published.
   */
  static AtomicFile replacing(const std::string& path);

  /**
   * A file that will take a name nobody has taken in `directory` (publishIfFree()): unnamed
   * (O_TMPFILE) where the file system allows it, so that not even SIGKILL or a power cut leaves
   * anything behind; else a temporary `.<stem>.<6 random characters>.tmp`, which no reader takes
   * for a real file. Mode 0666 less the umask.
   */
  static AtomicFile creating(const std::string& directory, const std::string& stem);

  AtomicFile(AtomicFile&& other) noexcept;
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  AtomicFile& operator=(AtomicFile&&) = delete;
  ~AtomicFile();

  /// Writes straight to the file (nothing is held in memory).
  void write(const void* data, std::size_t size);
  void write(const std::string& bytes) { write(bytes.data(), bytes.size()); }

  /// Whether the temporary file has no name (O_TMPFILE).
  bool unnamed() const { return temp_path_.empty(); }

  /**
   * Syncs the file, names it `path` (replacing a file of that name: rename()), then syncs the
   * folder where it can: the file itself is complete either way, so a folder that cannot be synced
   * is no failure.
   */
  void publishReplacing(const std::string& path);

  /**
   * Names the file `path` unless that name exists: then returns false and the file waits for
   * another name. The data is synced before the first name is tried. Once named, the folder is
   * synced; if that fails, the new name is removed again and SYNC_DIRECTORY thrown (EINVAL, a file
   * system that cannot sync folders, passes).
   */
  bool publishIfFree(const std::string& path);

private:
  AtomicFile(int fd, std::string directory, std::string temp_path);
  /// fsync, and close a named file (an unnamed one must stay open until it is linked).
  void sync();

  int fd_;
  std::string directory_;
  std::string temp_path_;  ///< "" for an unnamed file
  bool synced_ = false;
  bool published_ = false;
};

/**
 * Writes `path` atomically (AtomicFile::replacing()), `produce` handing the file its bytes as they
 * are made. The map files' form of the writer: a failure throws MapBuilderError "cannot write
 * <path>: <what failed>: <reason>".
 */
void writeFileAtomically(const std::string& path, const std::function<void(AtomicFile&)>& produce);
void writeFileAtomically(const std::string& path, const std::string& bytes);

}  // namespace map_builder::core
