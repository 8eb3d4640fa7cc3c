// The helpers every loader shares (loaders_internal.h): how messages print, how faults are thrown
// or tolerated, how exclude_models matches, and the path lists of the environment.

#include "loaders/internal/loaders_internal.h"

#include <cxxabi.h>
#include <fnmatch.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <typeinfo>

#include "map_builder/util/number_format.h"

namespace map_builder::core
{
namespace detail
{
std::string number(double value)
{
  return formatSignificant(value, 9);
}

ModelLoadError modelLoadError(const std::string& path, const std::string& reason)
{
  return ModelLoadError("Cannot load model \"" + path + "\": " + clipped(reason, MAX_REASON_BYTES));
}

std::string describeException(const std::exception& error)
{
  int status = -1;
  const char* mangled = typeid(error).name();
  char* demangled = abi::__cxa_demangle(mangled, nullptr, nullptr, &status);
  const std::string type = status == 0 && demangled != nullptr ? demangled : mangled;
  std::free(demangled);
  return type + ": " + clippedMessage(error.what());
}

std::string notARegularFile(const std::string& path)
{
  namespace fs = std::filesystem;
  std::error_code error;
  const fs::file_status status = fs::status(path, error);
  switch (status.type())
  {
    case fs::file_type::regular:
      return "";
    case fs::file_type::not_found:
      return "the file does not exist";
    case fs::file_type::directory:
      return "it is a directory, not a file";
    case fs::file_type::fifo:
      return "it is a FIFO (named pipe), not a regular file: it is not read";
    case fs::file_type::socket:
      return "it is a socket, not a regular file: it is not read";
    case fs::file_type::character:
    case fs::file_type::block:
      return "it is a device, not a regular file: it is not read";
    default:
      return error ? "it cannot be examined: " + error.message() : "it is not a regular file: it is not read";
  }
}

void requireRegularFile(const std::string& path)
{
  const std::string reason = notARegularFile(path);
  if (!reason.empty())
    throw modelLoadError(path, reason);
}

std::string outOfMemory()
{
  return "ran out of memory while loading it (std::bad_alloc: a size or count it declares is larger than "
         "this machine can hold, or the model is)";
}

void failAt(const std::string& path, const std::string& where, const std::string& reason)
{
  throw modelLoadError(path, where + ": " + reason);
}

ExcludePatterns::ExcludePatterns(const std::vector<std::string>& patterns)
  : patterns_(patterns), used_(patterns.size(), false)
{
}

bool ExcludePatterns::matches(const std::string& name, const std::string& scoped)
{
  bool any = false;
  for (std::size_t p = 0; p < patterns_.size(); ++p)
  {
    const char* pattern = patterns_[p].c_str();
    if (fnmatch(pattern, name.c_str(), 0) == 0 || fnmatch(pattern, scoped.c_str(), 0) == 0)
      used_[p] = any = true;
  }
  return any;
}

void ExcludePatterns::warnUnused(const std::string& path, const std::string& tail, LoadedModel& model) const
{
  for (std::size_t p = 0; p < patterns_.size(); ++p)
    if (!used_[p])
      model.warnings.push_back(path + ": exclude_models pattern '" + patterns_[p] + "' " + tail);
}

void tolerateFault(const std::string& path, const std::string& what, const ModelLoadOptions& options,
                   LoadedModel& model, const std::string& why)
{
  if (options.strict_world)
    throw modelLoadError(path, what + " (refused: strict_world is set; Gazebo 11 tolerates it" +
                                   (why.empty() ? std::string() : ": " + why) + ")");
  model.warnings.push_back(path + ": " + what + (why.empty() ? std::string() : " (tolerated: " + why + ")"));
}

std::string environmentVariable(const char* name)
{
  const char* value = std::getenv(name);
  return value == nullptr ? "" : value;
}

void addUnique(std::vector<std::string>& list, const std::string& item)
{
  if (!item.empty() && std::find(list.begin(), list.end(), item) == list.end())
    list.push_back(item);
}

}  // namespace detail
}  // namespace map_builder::core
