// Fuel URIs read from the local Fuel cache (see internal/fuel_cache.h for gz-fuel-tools' rules).

#include "loaders/gazebo/internal/fuel_cache.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <utility>

#include "loaders/internal/load_inputs.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/text.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
namespace fs = std::filesystem;

/// gz::common::lowercase(): byte by byte, in the C locale.
std::string lower(std::string text)
{
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return std::tolower(c); });
  return text;
}

std::string trimmed(const std::string& text)
{
  const std::size_t first = text.find_first_not_of(" \t\r\n");
  if (first == std::string::npos)
    return "";
  return text.substr(first, text.find_last_not_of(" \t\r\n") - first + 1);
}

bool isDirectory(const fs::path& path)
{
  std::error_code error;
  return fs::is_directory(path, error);
}

bool pathExists(const fs::path& path)
{
  std::error_code error;
  return fs::exists(path, error);
}

/// The sub-folders of `dir` in name order (an unreadable folder has none).
std::vector<fs::path> subfolders(const fs::path& dir)
{
  std::vector<fs::path> folders;
  std::error_code error;
  for (fs::directory_iterator it(dir, error), end; !error && it != end; it.increment(error))
    if (isDirectory(it->path()))
      folders.push_back(it->path());
  std::sort(folders.begin(), folders.end());
  return folders;
}

/// The characters gz-common's URIPath::Valid() allows (space included, "as gz-fuel-tools now has
/// URIs with unencoded spaces"), and '?' and '#' that start a query or fragment.
bool validUriText(const std::string& text)
{
  static const std::string allowed =
      "qwertzuiopasdfghjklyxcvbnmQWERTZUIOPASDFGHJKLYXCVBNM0123456789/:@%-._~!$&'()*+,;=[] ?#";
  return text.find_first_not_of(allowed) == std::string::npos;
}

/// gz-common's URI parse and Str(): runs of '/' become one, a trailing '/' stays.
std::string collapseSlashes(const std::string& text)
{
  std::string out;
  for (char c : text)
    if (c != '/' || out.empty() || out.back() != '/')
      out += c;
  return out;
}

// gz-fuel-tools src/FuelClient.cc, FuelClientPrivate: kModelUrlRegexStr, kModelFileUrlRegexStr,
// kWorldUrlRegexStr, kWorldFileUrlRegexStr (the same in ignition-fuel-tools 4 and gz-fuel-tools 11).
// Groups: 1 scheme, 2 server, 3 API version, 4 owner, 5 name, 6 version, 7 file path.
const char* const RESOURCE_URL =
    "^([[:alnum:]\\.\\+\\-]+):\\/\\/([^\\/\\s]+)\\/+([0-9]+[.][0-9]+)?\\/*"
    "([^\\/\\s]+)\\/+KIND\\/+([^\\/]+)\\/*([0-9]*|tip)/?";
const char* const RESOURCE_FILE_URL =
    "^([[:alnum:]\\.\\+\\-]+):\\/\\/([^\\/\\s]+)\\/+([0-9]+[.][0-9]+)?\\/*"
    "([^\\/\\s]+)\\/+KIND\\/+([^\\/]+)\\/+([0-9]*|tip)\\/+files\\/+(.*)/?";

std::regex kindRegex(std::string pattern, const char* kind)
{
  pattern.replace(pattern.find("KIND"), 4, kind);
  return std::regex(pattern);
}

/// ModelIdentifier::SetVersionStr(): "" and "tip" are 0; digits through std::stoi, whose
/// out_of_range gz-fuel-tools does not catch (nullopt here: no such URI is taken).
std::optional<unsigned> uriVersion(const std::string& text, bool& valid)
{
  valid = true;
  if (text.empty() || text == "tip")
    return std::nullopt;
  errno = 0;
  const unsigned long value = std::strtoul(text.c_str(), nullptr, 10);
  if (errno != 0 || value > static_cast<unsigned long>(INT_MAX))
  {
    valid = false;
    return std::nullopt;
  }
  if (value == 0)
    return std::nullopt;
  return static_cast<unsigned>(value);
}

/// A version folder's number: its name of digits alone, above 0 (what VersionStr() writes).
std::optional<unsigned> folderVersion(const std::string& name)
{
  if (name.empty() || name.size() > 9 || name.find_first_not_of("0123456789") != std::string::npos)
    return std::nullopt;
  const unsigned long value = std::strtoul(name.c_str(), nullptr, 10);
  return value == 0 ? std::nullopt : std::optional<unsigned>(static_cast<unsigned>(value));
}

/// The folder names of a host in the cache: as written (uriToPath() up to gz-fuel-tools 8) and
/// with ':' and '@' percent-encoded (sanitizeAuthority(), gz-fuel-tools 9 and later).
std::vector<std::string> hostFolders(const std::string& host)
{
  std::string sanitized;
  for (char c : host)
    sanitized += c == ':' ? std::string("%3A") : c == '@' ? std::string("%40") : std::string(1, c);
  std::vector<std::string> folders = { host };
  if (sanitized != host)
    folders.push_back(sanitized);
  return folders;
}

std::string joined(const std::vector<fs::path>& paths)
{
  std::string text;
  for (const fs::path& path : paths)
    text += (text.empty() ? "" : ", ") + path.string();
  if (text.empty())
    return "(no Fuel cache folder: HOME, GZ_FUEL_CACHE_PATH and IGN_FUEL_CACHE_PATH are unset)";
  return text;
}

struct VersionFolder
{
  unsigned version = 0;
  fs::path dir;
};

/// Every version folder of the URI's model or world below one cache folder, owner and name
/// compared lowercased (LocalCachePrivate::ModelsInServer / WorldsInServer, then MatchingModel /
/// MatchingWorld: `_id == id` compares UniqueName(), of lowercased owner and name).
std::vector<VersionFolder> versionFolders(const fs::path& root, const std::string& host_folder, const FuelUri& fuel)
{
  std::vector<VersionFolder> found;
  for (const fs::path& owner : subfolders(root / host_folder))
  {
    if (lower(owner.filename().string()) != fuel.owner)
      continue;
    for (const fs::path& name : subfolders(owner / fuel.kindFolder()))
    {
      if (lower(name.filename().string()) != fuel.name)
        continue;
      for (const fs::path& dir : subfolders(name))
      {
        const std::optional<unsigned> version = folderVersion(dir.filename().string());
        // A model's version folder counts only with its model.config; a world's always.
        if (version && (fuel.kind == FuelUri::Kind::WORLD || pathExists(dir / "model.config")))
          found.push_back({ *version, dir });
      }
    }
  }
  return found;
}

/// The folder LocalCache::MatchingModel() returns: the version asked for, else (none asked for)
/// the highest; among equal ones the first in path order.
std::optional<VersionFolder> pick(const std::vector<VersionFolder>& folders, const std::optional<unsigned>& version)
{
  std::optional<VersionFolder> best;
  for (const VersionFolder& folder : folders)
  {
    if (version && folder.version == *version)
      return folder;
    if (!version && (!best || folder.version > best->version))
      best = folder;
  }
  return best;
}

std::string versionList(std::vector<VersionFolder> folders)
{
  std::sort(folders.begin(), folders.end(),
            [](const VersionFolder& a, const VersionFolder& b) { return a.version < b.version; });
  std::string text;
  for (std::size_t i = 0; i < folders.size(); ++i)
    if (i == 0 || folders[i].version != folders[i - 1].version)
      text += (text.empty() ? "" : ", ") + std::to_string(folders[i].version);
  return text;
}

/// The other of fuel.gazebosim.org and fuel.ignitionrobotics.org, or "".
std::string otherFuelHost(const std::string& host)
{
  if (host == "fuel.gazebosim.org")
    return "fuel.ignitionrobotics.org";
  if (host == "fuel.ignitionrobotics.org")
    return "fuel.gazebosim.org";
  return "";
}

std::string downloadHint(const FuelUri& fuel)
{
  return "nothing is downloaded: `gz fuel download -u \"" + fuel.resource_uri +
         "\"` (`ign fuel download` with Ignition) downloads it";
}

}  // namespace

std::optional<FuelUri> parseFuelUri(const std::string& text)
{
  static const std::regex model_url = kindRegex(RESOURCE_URL, "models");
  static const std::regex model_file_url = kindRegex(RESOURCE_FILE_URL, "models");
  static const std::regex world_url = kindRegex(RESOURCE_URL, "worlds");
  static const std::regex world_file_url = kindRegex(RESOURCE_FILE_URL, "worlds");

  const std::string uri = trimmed(text);
  const std::size_t colon = uri.find("://");
  if (colon == std::string::npos)
    return std::nullopt;
  const std::string scheme = lower(uri.substr(0, colon));
  std::string rest = uri.substr(colon + 3);
  // gz-fuel-tools takes any scheme its regexes match; Gazebo 11 (FuelModelDatabase) only these.
  // An empty host ("https:///x") is no URI to gz-common.
  if ((scheme != "http" && scheme != "https") || rest.empty() || rest[0] == '/' || !validUriText(rest))
    return std::nullopt;
  const std::string normal = scheme + "://" + collapseSlashes(rest);

  struct Form
  {
    const std::regex* regex;
    FuelUri::Kind kind;
    bool file;
  };
  // src/Interface.cc fetchResourceWithClient(): model, model file, world, world file.
  for (const Form& form :
       { Form{ &model_url, FuelUri::Kind::MODEL, false }, Form{ &model_file_url, FuelUri::Kind::MODEL, true },
         Form{ &world_url, FuelUri::Kind::WORLD, false }, Form{ &world_file_url, FuelUri::Kind::WORLD, true } })
  {
    std::smatch match;
    if (!std::regex_match(normal, match, *form.regex))
      continue;
    FuelUri fuel;
    fuel.uri = uri;
    fuel.scheme = scheme;
    fuel.host = match[2];
    if (fuel.host == "." || fuel.host == "..")
      return std::nullopt;  // it names a cache folder: never one outside the cache
    fuel.owner = lower(match[4]);
    fuel.kind = form.kind;
    fuel.name = lower(match[5]);
    bool valid = true;
    fuel.version = uriVersion(match[6], valid);
    if (!valid)
      return std::nullopt;
    const std::string api = match[3];
    fuel.resource_uri = scheme + "://" + fuel.host + (api.empty() ? "" : "/" + api) + "/" + std::string(match[4]) +
                        "/" + fuel.kindFolder() + "/" + std::string(match[5]) +
                        (match[6].length() ? "/" + std::string(match[6]) : "");
    if (form.file)
    {
      // FuelClient::CachedModelFile(): the path split at '/' and joined again.
      std::string path;
      std::istringstream parts(match[7]);
      for (std::string part; std::getline(parts, part, '/');)
        if (!part.empty())
          path += (path.empty() ? "" : "/") + part;
      fuel.file = path;
    }
    return fuel;
  }
  return std::nullopt;
}

std::optional<std::string> processEnvironment(const std::string& name)
{
  const char* value = std::getenv(name.c_str());
  return value == nullptr ? std::nullopt : std::optional<std::string>(value);
}

namespace
{
/// The absolute `path:` of the top-level `cache:` mapping in a Fuel config.yaml, or "".
/// (ClientConfig::LoadConfig() reads it with libyaml; block style is what its template shows.)
std::string configCachePath(const fs::path& cache)
{
  for (const char* name : { "config.yaml", "config.yml" })
  {
    recordFileRead((cache / name).string());  // it moves the cache folder: an input of every lookup
    std::ifstream in(cache / name);
    if (!in)
      continue;
    bool in_cache = false;
    for (std::string line; std::getline(in, line);)
    {
      const std::string content = trimmed(line.substr(0, line.find('#')));
      if (content.empty())
        continue;
      const bool top_level = !std::isspace(static_cast<unsigned char>(line[0]));
      if (top_level)
        in_cache = content == "cache:";
      else if (in_cache && content.compare(0, 5, "path:") == 0)
      {
        std::string value = trimmed(content.substr(5));
        if (value.size() >= 2 && (value[0] == '"' || value[0] == '\'') && value.back() == value[0])
          value = value.substr(1, value.size() - 2);
        return fs::path(value).is_absolute() ? value : "";
      }
    }
    return "";  // ClientConfig() reads config.yml only without config.yaml
  }
  return "";
}
}  // namespace

std::vector<fs::path> fuelCacheRoots(const EnvironmentGetter& environment)
{
  // gz-common env(): an empty value is no value.
  auto variable = [&environment](const char* name) -> std::string
  {
    const std::optional<std::string> value = environment(name);
    return value ? *value : "";
  };
  const std::string gz_path = variable("GZ_FUEL_CACHE_PATH");
  const std::string ign_path = variable("IGN_FUEL_CACHE_PATH");
  const std::string home = variable("HOME");

  std::vector<fs::path> roots;
  auto add = [&roots](const fs::path& path)
  {
    if (path.empty())
      return;
    const fs::path normal = path.lexically_normal();
    if (std::find(roots.begin(), roots.end(), normal) == roots.end())
      roots.push_back(normal);
  };
  fs::path gz_default;
  if (!home.empty())
  {
    gz_default = fs::path(home) / ".gz" / "fuel";
    const std::string configured = configCachePath(gz_default);
    if (!configured.empty())
      gz_default = configured;
  }

  // gz-fuel-tools 8 and later (ClientConfig(): GZ_FUEL_CACHE_PATH, then in 8 and 9 the deprecated
  // IGN_FUEL_CACHE_PATH; a value that is no folder: gzerr and the default).
  if (!gz_path.empty())
    add(isDirectory(gz_path) ? fs::path(gz_path) : gz_default);
  else if (!ign_path.empty() && isDirectory(ign_path))
  {
    add(ign_path);    // gz-fuel-tools 8 and 9
    add(gz_default);  // gz-fuel-tools 10 and later no longer read IGN_FUEL_CACHE_PATH
  }
  else
    add(gz_default);
  // ignition-fuel-tools 4 to 7 (ClientConfig(): IGN_FUEL_CACHE_PATH; a value that is no folder:
  // ignerr and the default).
  if (!ign_path.empty() && isDirectory(ign_path))
    add(ign_path);
  else if (!home.empty())
    add(fs::path(home) / ".ignition" / "fuel");
  return roots;
}

FuelResolution resolveFuelUri(const std::string& uri, const std::vector<fs::path>& roots)
{
  FuelResolution resolution;
  const std::optional<FuelUri> parsed = parseFuelUri(uri);
  if (!parsed)
  {
    resolution.reason =
        "not a Fuel URI: Fuel names a model as http(s)://HOST[/1.0]/OWNER/models/NAME[/VERSION], "
        "a world with worlds/ instead of models/, and a file in either with "
        ".../VERSION/files/PATH";
    return resolution;
  }
  const FuelUri& fuel = *parsed;
  const std::vector<std::string> host_folders = hostFolders(fuel.host);

  std::string cached_elsewhere;  // the versions cached in the first folder that has some, for the message
  for (const fs::path& root : roots)
  {
    for (const std::string& host_folder : host_folders)
    {
      const std::vector<VersionFolder> folders = versionFolders(root, host_folder, fuel);
      const std::optional<VersionFolder> chosen = pick(folders, fuel.version);
      if (!chosen)
      {
        if (!folders.empty() && cached_elsewhere.empty())
        {
          const std::string versions = versionList(folders);
          const bool several = versions.find(',') != std::string::npos;
          cached_elsewhere = std::string("; ") + (several ? "versions " : "version ") + versions + " of it " +
                             (several ? "are" : "is") + " cached in " + root.string();
        }
        continue;
      }
      resolution.version_dir = chosen->dir;
      resolution.version = chosen->version;
      if (!fuel.file)
      {
        resolution.path = chosen->dir;
        return resolution;
      }
      const fs::path file = (chosen->dir / *fuel.file).lexically_normal();
      const fs::path inside = file.lexically_relative(chosen->dir);
      if (fuel.file->empty())
        resolution.reason = "the URI names no file after files/";
      else if (inside.empty() || *inside.begin() == "..")
        resolution.reason = "the file path '" + *fuel.file + "' leaves the model's folder " + chosen->dir.string();
      else if (!pathExists(file))
        resolution.reason = "version " + std::to_string(chosen->version) + " of the " +
                            (fuel.kind == FuelUri::Kind::MODEL ? "model" : "world") + " is cached in " +
                            chosen->dir.string() + ", without '" + *fuel.file + "'";
      else
        resolution.path = file;
      if (!resolution.found())
        resolution.version_dir.clear();
      return resolution;
    }
  }

  const std::string wanted = fuel.host + "/" + fuel.owner + "/" + fuel.kindFolder() + "/" + fuel.name + "/" +
                             (fuel.version ? std::to_string(*fuel.version) : std::string("<highest version>"));
  std::string hint = cached_elsewhere;
  // The old and the new host keep their models apart (no alias in gz-fuel-tools): say so when the
  // other one holds it.
  const std::string other = otherFuelHost(fuel.host);
  if (hint.empty() && !other.empty())
  {
    for (const fs::path& root : roots)
    {
      if (!versionFolders(root, other, fuel).empty())
      {
        hint = "; " + (root / other).string() + " holds it, but Gazebo looks only in the folder of the URI's host";
        break;
      }
    }
  }
  resolution.reason = "not in the Fuel cache: looked for " + clipped(wanted) + " in " + joined(roots) + hint + "; " +
                      downloadHint(fuel);
  return resolution;
}

fs::path requireFuelPath(const std::string& uri, const std::vector<fs::path>& roots)
{
  const FuelResolution resolution = resolveFuelUri(uri, roots);
  if (!resolution.found())
    throw ModelLoadError("Fuel URI '" + clipped(trimmed(uri)) + "' cannot be resolved (" + resolution.reason + ")");
  return resolution.path;
}

}  // namespace detail
}  // namespace map_builder::core
