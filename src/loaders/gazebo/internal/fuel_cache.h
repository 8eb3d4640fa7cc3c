#pragma once

// Private to the Gazebo loader (and its tests): Fuel URIs read from the local Fuel cache, as
// gz-fuel-tools finds them there, never downloaded. Gazebo 11 (ignition-fuel-tools 4), Fortress
// (ignition-fuel-tools 7) and gz-sim Garden and later (gz-fuel-tools 8 and later) accept
//   <include><uri>https://fuel.gazebosim.org/1.0/OpenRobotics/models/Ambulance</uri></include>
// and read a downloaded model from the cache. The rules below are gz-fuel-tools', read in its
// sources (branches ign-fuel-tools4 to gz-fuel-tools11):
//
// * URI forms: src/FuelClient.cc, the regexes kModelUrlRegexStr, kModelFileUrlRegexStr,
//   kWorldUrlRegexStr and kWorldFileUrlRegexStr, tried in the order of src/Interface.cc
//   fetchResourceWithClient() (model, model file, world, world file), on the URI as gz-common's
//   URI class rewrites it (src/URI.cc in gz-common: runs of '/' become one, nothing is
//   percent-decoded). The API version ("/1.0") is optional, so are trailing slashes; a version of
//   "", "tip" or "0" means the highest cached one (ModelIdentifier::SetVersionStr); a file URI
//   needs a version and "/files/".
// * Owner and name are lowercased (ModelIdentifier::SetOwner, SetName: common::lowercase), both in
//   the URI and in the cache's folder names, so they match in any letter case. The host is not:
//   it names its folder as written. Nothing is percent-decoded: "Rescue%20Randy" is the folder
//   "rescue%20randy", not "rescue randy" (the Fuel server accepts unencoded spaces).
// * Layout: CACHE/HOST/OWNER/models/NAME/VERSION/ (worlds/ for worlds), VERSION a positive
//   integer (LocalCache::SaveModel, ModelIdentifier::VersionStr); a model's version folder holds
//   model.config (LocalCachePrivate::ModelsInServer). HOST is the URI's own host
//   (LocalCache::MatchingModel, gz-fuel-tools 9.0.2 and later, commit f379bd7 "Fix LocalCache so
//   that models/worlds downloaded via fuel.ignitionrobotics.org can be found in the cache"), with
//   ':' and '@' written %3A and %40 from gz-fuel-tools 9 (Helpers.cc sanitizeAuthority).
// * fuel.ignitionrobotics.org: there is no alias. The old host is only warned about
//   (FuelClientPrivate::CheckForDeprecatedUri, ignition-fuel-tools 4 to gz-fuel-tools 8); a model
//   downloaded through it is saved under CACHE/fuel.ignitionrobotics.org/ (FuelClient_TEST.cc
//   DownloadModel, run for both hosts since commit 1a7a3b6) and found only there.
// * Files inside a model: gz-fuel-tools rewrites the model:// mesh, material and actor URIs of a
//   model's SDF file into https://HOST/1.0/OWNER/models/NAME/VERSION/files/PATH when it saves the
//   model (LocalCachePrivate::FixPaths, FixPathsInUri); such a URI is the file PATH of that cached
//   version (FuelClient::CachedModelFile). Relative mesh URIs stay relative to the SDF file.
//
// Two decisions differ on purpose, both only for folders gz-fuel-tools never writes: a version
// folder is one named by digits alone (gz-fuel-tools reads "3.bak" as version 3 and a folder
// "tip" as version 0, which it then returns for an unversioned URI in directory order), and a
// file path may not leave its model folder through "..".

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace map_builder::core
{
namespace detail
{
/// What a Fuel URI names.
struct FuelUri
{
  enum class Kind
  {
    MODEL,
    WORLD
  };
  std::string uri;     ///< as given, without surrounding white space
  std::string scheme;  ///< "http" or "https", lowercased
  std::string host;    ///< the server as written (with its port, if any): it names the cache folder
  std::string owner;   ///< lowercased
  Kind kind = Kind::MODEL;
  std::string name;  ///< lowercased
  /// The version asked for; nullopt for none, "tip" or 0 (the highest cached one).
  std::optional<unsigned> version;
  /// For a file URI (".../VERSION/files/PATH"): PATH, its '/'-separated parts without empty ones.
  std::optional<std::string> file;
  /// The model or world itself (a file URI without "/files/PATH"): what `gz fuel download -u` takes.
  std::string resource_uri;

  /// "models" or "worlds", the cache folder of the kind.
  const char* kindFolder() const { return kind == Kind::MODEL ? "models" : "worlds"; }
};

/**
 * The Fuel model, model file, world or world file that `uri` names (http or https, any host), or
 * nullopt for anything else: model://, file://, a plain path, or an http(s) URI of another form.
 * Surrounding white space is ignored, as sdformat ignores it.
 */
std::optional<FuelUri> parseFuelUri(const std::string& uri);

/// Reads an environment variable; nullopt when it is not set.
using EnvironmentGetter = std::function<std::optional<std::string>(const std::string& name)>;

/// The process environment (std::getenv).
std::optional<std::string> processEnvironment(const std::string& name);

/**
 * The Fuel cache folders, in the order they are searched: the one of gz-sim Garden and later
 * (gz-fuel-tools 8+), then the one of Fortress and Gazebo 11 (ignition-fuel-tools 4 to 7), each
 * once (src/ClientConfig.cc, ClientConfig() and LoadConfig()):
 *
 *  gz-fuel-tools 8+: GZ_FUEL_CACHE_PATH; else IGN_FUEL_CACHE_PATH (gz-fuel-tools 8 and 9 only,
 *    deprecated: gz-fuel-tools 10+ read ~/.gz/fuel then, which follows it); else ~/.gz/fuel, or
 *    the absolute `cache: path:` of ~/.gz/fuel/config.yaml (or config.yml) when it has one.
 *  ignition-fuel-tools 4 to 7: IGN_FUEL_CACHE_PATH; else ~/.ignition/fuel.
 *
 * A variable that is empty counts as unset (gz-common env()); one naming no folder is ignored
 * with the default used instead, as ClientConfig() does. Without HOME the defaults are left out
 * (gz-fuel-tools would use a folder of the working directory). Folders are listed whether or not
 * they exist.
 */
std::vector<std::filesystem::path> fuelCacheRoots(const EnvironmentGetter& environment = processEnvironment);

/// Where a Fuel URI was found, or why not.
struct FuelResolution
{
  /// The model or world version folder, or the file inside it; empty when not found.
  std::filesystem::path path;
  /// The version folder (CACHE/HOST/OWNER/models/NAME/VERSION) when one was found.
  std::filesystem::path version_dir;
  unsigned version = 0;  ///< that folder's version
  /// When `path` is empty: why, for an error message that names the URI (it names every cache
  /// folder searched and ends with the command that downloads the model), e.g. "not in the Fuel
  /// cache: looked for fuel.gazebosim.org/openrobotics/models/ambulance/<highest version> in
  /// /home/u/.gz/fuel, /home/u/.ignition/fuel; nothing is downloaded: `gz fuel download -u
  /// "https://fuel.gazebosim.org/1.0/OpenRobotics/models/Ambulance"` (`ign fuel download` with
  /// Ignition) downloads it".
  std::string reason;

  bool found() const { return !path.empty(); }
};

/**
 * Finds `uri` in the cache folders `roots` (fuelCacheRoots()), the first folder holding the
 * model winning: its highest version or the version asked for, then the file asked for inside
 * it. A URI that parseFuelUri() does not take is not found, with that as the reason.
 */
FuelResolution resolveFuelUri(const std::string& uri, const std::vector<std::filesystem::path>& roots);

/**
 * resolveFuelUri()'s path.
 * @throws ModelLoadError "Fuel URI '<uri>' cannot be resolved (<reason>)" when it is not found.
 */
std::filesystem::path requireFuelPath(const std::string& uri, const std::vector<std::filesystem::path>& roots);

}  // namespace detail
}  // namespace map_builder::core
