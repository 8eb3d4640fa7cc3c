// Fuel URIs resolved from a Fuel cache the tests write (nothing is downloaded): a small model in
// the layouts gz-fuel-tools writes under ~/.gz/fuel (gz-sim Garden and later) and ~/.ignition/fuel
// (Fortress, Gazebo 11). Every expected value follows a gz-fuel-tools rule, cited where it is
// used (file and function in github.com/gazebosim/gz-fuel-tools, branches ign-fuel-tools4 to
// gz-fuel-tools11; see src/loaders/gazebo/internal/fuel_cache.h).

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "loaders/gazebo/internal/fuel_cache.h"
#include "map_builder/util/errors.h"

namespace map_builder::core
{
namespace
{
namespace fs = std::filesystem;
using detail::fuelCacheRoots;
using detail::FuelUri;
using detail::parseFuelUri;
using detail::resolveFuelUri;

const std::string AMBULANCE = "https://fuel.gazebosim.org/1.0/OpenRobotics/models/Ambulance";

class FuelCache : public ::testing::Test
{
protected:
  FuelCache()
  {
    std::string pattern = (fs::temp_directory_path() / "map_builder_fuel_test_XXXXXX").string();
    EXPECT_NE(mkdtemp(&pattern[0]), nullptr);
    dir_ = pattern;
    home_ = dir_ / "home";
    gz_root_ = home_ / ".gz" / "fuel";
    ign_root_ = home_ / ".ignition" / "fuel";
    fs::create_directories(gz_root_);
    fs::create_directories(ign_root_);
  }
  ~FuelCache() override
  {
    std::error_code ignored;
    fs::remove_all(dir_, ignored);
  }

  static void write(const fs::path& path, const std::string& text)
  {
    fs::create_directories(path.parent_path());
    std::ofstream(path, std::ios::binary) << text;
  }

  /// A model version folder as LocalCache::SaveModel() leaves it: model.config, model.sdf whose
  /// mesh URI FixPaths() rewrote to the Fuel file URL, and the mesh.
  static fs::path model(const fs::path& root, const std::string& host, const std::string& owner,
                        const std::string& name, const std::string& version)
  {
    const fs::path dir = root / host / owner / "models" / name / version;
    write(dir / "model.config",
          "<?xml version=\"1.0\"?>\n<model><name>" + name + "</name><sdf version=\"1.6\">model.sdf</sdf></model>\n");
    write(dir / "model.sdf", "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\"><model name=\"" + name +
                                 "\"><static>true</static><link name=\"l\"><collision name=\"c\"><geometry>"
                                 "<mesh><uri>https://" +
                                 host + "/1.0/" + owner + "/models/" + name + "/" + version +
                                 "/files/meshes/body.obj</uri></mesh></geometry></collision></link></model></sdf>\n");
    write(dir / "meshes" / "body.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    return dir;
  }

  /// An environment of `values` only.
  static detail::EnvironmentGetter environment(const std::map<std::string, std::string>& values)
  {
    return [values](const std::string& name) -> std::optional<std::string>
    {
      const auto found = values.find(name);
      return found == values.end() ? std::nullopt : std::optional<std::string>(found->second);
    };
  }

  std::vector<fs::path> bothRoots() const { return { gz_root_, ign_root_ }; }

  fs::path dir_, home_, gz_root_, ign_root_;
};

// ---------------------------------------------------------------- URI forms

TEST(FuelUriForms, ModelUrl)
{
  // FuelClient.cc kModelUrlRegexStr: scheme://server/[API version/]owner/models/name[/version][/];
  // ModelIdentifier::SetOwner and SetName lowercase (common::lowercase).
  const std::optional<FuelUri> fuel = parseFuelUri(AMBULANCE);
  ASSERT_TRUE(fuel);
  EXPECT_EQ(fuel->scheme, "https");
  EXPECT_EQ(fuel->host, "fuel.gazebosim.org");
  EXPECT_EQ(fuel->owner, "openrobotics");
  EXPECT_EQ(fuel->kind, FuelUri::Kind::MODEL);
  EXPECT_EQ(fuel->name, "ambulance");
  EXPECT_FALSE(fuel->version);
  EXPECT_FALSE(fuel->file);
  EXPECT_EQ(fuel->resource_uri, AMBULANCE);

  // The API version is optional ("([0-9]+[.][0-9]+)?"), so is the trailing '/' ("/?").
  const std::optional<FuelUri> short_form = parseFuelUri("https://fuel.gazebosim.org/OpenRobotics/models/Ambulance/2/");
  ASSERT_TRUE(short_form);
  EXPECT_EQ(short_form->owner, "openrobotics");
  EXPECT_EQ(short_form->version, std::optional<unsigned>(2));
  EXPECT_EQ(short_form->resource_uri, "https://fuel.gazebosim.org/OpenRobotics/models/Ambulance/2");
  ASSERT_TRUE(parseFuelUri(AMBULANCE + "/"));
  EXPECT_FALSE(parseFuelUri(AMBULANCE + "/")->version);

  // ModelIdentifier::SetVersionStr: "tip" and "" are version 0, and so is "0" (std::stoi): the tip.
  EXPECT_FALSE(parseFuelUri(AMBULANCE + "/tip")->version);
  EXPECT_FALSE(parseFuelUri(AMBULANCE + "/0")->version);
  EXPECT_EQ(parseFuelUri(AMBULANCE + "/007")->version, std::optional<unsigned>(7));

  // gz-common URI::Str() joins the path's parts with single '/' (strtok drops empty parts).
  const std::optional<FuelUri> slashes =
      parseFuelUri("https://fuel.gazebosim.org//1.0//OpenRobotics//models//Ambulance//3//");
  ASSERT_TRUE(slashes);
  EXPECT_EQ(slashes->name, "ambulance");
  EXPECT_EQ(slashes->version, std::optional<unsigned>(3));

  // Spaces stay (gz-common URIPath::Valid allows them, "([^\/]+)" takes them); nothing is
  // percent-decoded; the host keeps its letter case (uriToPath() copies it).
  EXPECT_EQ(parseFuelUri("https://fuel.gazebosim.org/1.0/OpenRobotics/models/Ground Plane")->name, "ground plane");
  EXPECT_EQ(parseFuelUri("https://fuel.gazebosim.org/1.0/OpenRobotics/models/Rescue%20Randy")->name, "rescue%20randy");
  EXPECT_EQ(parseFuelUri("https://Fuel.GazeboSim.org/1.0/OpenRobotics/models/Ambulance")->host, "Fuel.GazeboSim.org");
  EXPECT_EQ(parseFuelUri("HTTP://fuel.gazebosim.org/1.0/OpenRobotics/models/Ambulance")->scheme, "http");
  EXPECT_EQ(parseFuelUri("  " + AMBULANCE + "\n")->uri, AMBULANCE);
  // A port is part of the server ("([^\/\s]+)").
  EXPECT_EQ(parseFuelUri("http://localhost:8000/1.0/me/models/box")->host, "localhost:8000");
}

TEST(FuelUriForms, WorldAndFileUrls)
{
  // kWorldUrlRegexStr: the same with worlds/.
  const std::optional<FuelUri> world = parseFuelUri("https://fuel.gazebosim.org/1.0/OpenRobotics/worlds/Empty/1");
  ASSERT_TRUE(world);
  EXPECT_EQ(world->kind, FuelUri::Kind::WORLD);
  EXPECT_EQ(world->name, "empty");
  EXPECT_EQ(world->version, std::optional<unsigned>(1));

  // kModelFileUrlRegexStr: .../models/name/version/files/path, the version required; FixPaths()
  // writes such URIs into a cached model's SDF file.
  const std::optional<FuelUri> file =
      parseFuelUri("https://fuel.gazebosim.org/1.0/owner/models/name/tip/files/meshes/x.dae");
  ASSERT_TRUE(file);
  EXPECT_EQ(file->kind, FuelUri::Kind::MODEL);
  EXPECT_FALSE(file->version);
  EXPECT_EQ(file->file, std::optional<std::string>("meshes/x.dae"));
  // fetchResourceWithClient() downloads the model: the URI up to "/files".
  EXPECT_EQ(file->resource_uri, "https://fuel.gazebosim.org/1.0/owner/models/name/tip");
  // CachedModelFile() splits the path at '/' and joins it again.
  const std::optional<FuelUri> radio =
      parseFuelUri("https://fuel.ignitionrobotics.org/1.0/OpenRobotics/models/Radio/4/files/meshes//Radio.dae/");
  ASSERT_TRUE(radio);
  EXPECT_EQ(radio->version, std::optional<unsigned>(4));
  EXPECT_EQ(radio->file, std::optional<std::string>("meshes/Radio.dae"));
  // kWorldFileUrlRegexStr.
  const std::optional<FuelUri> world_file =
      parseFuelUri("https://fuel.gazebosim.org/1.0/OpenRobotics/worlds/Empty/2/files/thumbnails/1.png");
  ASSERT_TRUE(world_file);
  EXPECT_EQ(world_file->kind, FuelUri::Kind::WORLD);
  EXPECT_EQ(world_file->file, std::optional<std::string>("thumbnails/1.png"));
}

TEST(FuelUriForms, OtherUrisAreNotFuelUris)
{
  for (const std::string uri :
       { "model://Ambulance", "model://Ambulance/meshes/ambulance.dae", "file:///tmp/x.dae", "meshes/x.dae",
         "/abs/x.dae", "package://pkg/meshes/x.dae", "https://example.com/a.obj",
         // The version is digits or "tip" ("([0-9]*|tip)").
         "https://fuel.gazebosim.org/1.0/OpenRobotics/models/Ambulance/latest",
         // A file needs "/files/" and a version (kModelFileUrlRegexStr).
         "https://fuel.gazebosim.org/1.0/OpenRobotics/models/Ambulance/2/meshes/x.dae",
         "https://fuel.gazebosim.org/1.0/OpenRobotics/models/Ambulance/files/meshes/x.dae",
         // The owner holds no white space ("([^\/\s]+)").
         "https://fuel.gazebosim.org/1.0/Open Robotics/models/Ambulance",
         // gz-common: a host is mandatory; characters outside URIPath::Valid()'s set.
         "https:///fuel.gazebosim.org/1.0/OpenRobotics/models/Ambulance",
         "https://fuel.gazebosim.org/1.0/OpenRobotics/models/Caf\xc3\xa9",
         // std::stoi's out_of_range, which ModelIdentifier::SetVersionStr does not catch.
         "https://fuel.gazebosim.org/1.0/OpenRobotics/models/Ambulance/99999999999",
         // Gazebo 11's FuelModelDatabase takes http and https only.
         "ftp://fuel.gazebosim.org/1.0/OpenRobotics/models/Ambulance" })
    EXPECT_FALSE(parseFuelUri(uri)) << uri;
}

// ---------------------------------------------------------------- cache folders

TEST_F(FuelCache, CacheRootsFollowTheEnvironment)
{
  const std::string home = home_.string();
  const fs::path gz_env = dir_ / "gz_env";
  const fs::path ign_env = dir_ / "ign_env";
  fs::create_directories(gz_env);
  fs::create_directories(ign_env);
  using Roots = std::vector<fs::path>;

  // ClientConfigPrivate(): ~/.gz/fuel (gz-fuel-tools 8+), ~/.ignition/fuel (ignition-fuel-tools 4 to 7).
  EXPECT_EQ(fuelCacheRoots(environment({ { "HOME", home } })), (Roots{ gz_root_, ign_root_ }));
  // ClientConfig(): GZ_FUEL_CACHE_PATH replaces gz-fuel-tools' default, not Ignition's.
  EXPECT_EQ(fuelCacheRoots(environment({ { "HOME", home }, { "GZ_FUEL_CACHE_PATH", gz_env.string() } })),
            (Roots{ gz_env, ign_root_ }));
  // IGN_FUEL_CACHE_PATH: Ignition's, and gz-fuel-tools 8 and 9's when GZ_FUEL_CACHE_PATH is unset
  // (deprecated; gz-fuel-tools 10+ read ~/.gz/fuel instead).
  EXPECT_EQ(fuelCacheRoots(environment({ { "HOME", home }, { "IGN_FUEL_CACHE_PATH", ign_env.string() } })),
            (Roots{ ign_env, gz_root_ }));
  EXPECT_EQ(fuelCacheRoots(environment({ { "HOME", home },
                                         { "GZ_FUEL_CACHE_PATH", gz_env.string() },
                                         { "IGN_FUEL_CACHE_PATH", ign_env.string() } })),
            (Roots{ gz_env, ign_env }));
  // gz-common env(): an empty value is unset. ClientConfig(): a value naming no folder is an
  // error and the default stays.
  EXPECT_EQ(fuelCacheRoots(environment({ { "HOME", home }, { "GZ_FUEL_CACHE_PATH", "" } })),
            (Roots{ gz_root_, ign_root_ }));
  EXPECT_EQ(fuelCacheRoots(environment({ { "HOME", home },
                                         { "GZ_FUEL_CACHE_PATH", (dir_ / "none").string() },
                                         { "IGN_FUEL_CACHE_PATH", (dir_ / "none").string() } })),
            (Roots{ gz_root_, ign_root_ }));
  // Without HOME gz-fuel-tools would use the working directory; map_builder never does.
  EXPECT_EQ(fuelCacheRoots(environment({})), Roots{});
  EXPECT_EQ(fuelCacheRoots(environment({ { "GZ_FUEL_CACHE_PATH", gz_env.string() } })), Roots{ gz_env });

  // ClientConfig() reads ~/.gz/fuel/config.yaml; LoadConfig(): its cache path replaces the
  // default unless GZ_FUEL_CACHE_PATH is set.
  write(gz_root_ / "config.yaml",
        "---\n# The list of servers.\nservers:\n  -\n    url: https://fuel.gazebosim.org\n\n"
        "cache:\n  path: " +
            (dir_ / "configured").string() + "\n");
  EXPECT_EQ(fuelCacheRoots(environment({ { "HOME", home } })), (Roots{ dir_ / "configured", ign_root_ }));
  EXPECT_EQ(fuelCacheRoots(environment({ { "HOME", home }, { "GZ_FUEL_CACHE_PATH", gz_env.string() } })),
            (Roots{ gz_env, ign_root_ }));
}

// ---------------------------------------------------------------- resolution

TEST_F(FuelCache, HighestOrRequestedVersion)
{
  // LocalCache::MatchingModel(): the version asked for, else the highest (numbers, not text: 10 > 2).
  model(gz_root_, "fuel.gazebosim.org", "openrobotics", "ambulance", "1");
  const fs::path v2 = model(gz_root_, "fuel.gazebosim.org", "openrobotics", "ambulance", "2");
  const fs::path v10 = model(gz_root_, "fuel.gazebosim.org", "openrobotics", "ambulance", "10");
  // LocalCachePrivate::ModelsInServer(): a version folder without model.config is no model.
  fs::create_directories(gz_root_ / "fuel.gazebosim.org/openrobotics/models/ambulance/11");
  // Folders gz-fuel-tools never writes (map_builder's choice, fuel_cache.h): not versions.
  model(gz_root_, "fuel.gazebosim.org", "openrobotics", "ambulance", "12.bak");
  model(gz_root_, "fuel.gazebosim.org", "openrobotics", "ambulance", "tip");

  for (const std::string& uri : { AMBULANCE, AMBULANCE + "/", AMBULANCE + "/tip", AMBULANCE + "/0" })
  {
    const detail::FuelResolution found = resolveFuelUri(uri, bothRoots());
    EXPECT_EQ(found.path, v10) << uri << ": " << found.reason;
    EXPECT_EQ(found.version, 10u) << uri;
  }
  EXPECT_EQ(resolveFuelUri(AMBULANCE + "/2", bothRoots()).path, v2);

  // A version not cached is not found (MatchingModel() returns no model: gz-fuel-tools would download it).
  const detail::FuelResolution missing = resolveFuelUri(AMBULANCE + "/3", bothRoots());
  EXPECT_FALSE(missing.found());
  EXPECT_EQ(missing.reason, "not in the Fuel cache: looked for fuel.gazebosim.org/openrobotics/models/ambulance/3 in " +
                                gz_root_.string() + ", " + ign_root_.string() +
                                "; versions 1, 2, 10 of it are cached in " + gz_root_.string() +
                                "; nothing is downloaded: `gz fuel download -u \"" + AMBULANCE +
                                "/3\"` (`ign fuel download` with Ignition) downloads it");
}

TEST_F(FuelCache, BothCacheLayouts)
{
  // Ignition (Fortress, Gazebo 11) writes ~/.ignition/fuel, gz-sim ~/.gz/fuel: the same layout.
  const fs::path ign = model(ign_root_, "fuel.gazebosim.org", "openrobotics", "ambulance", "3");
  EXPECT_EQ(resolveFuelUri(AMBULANCE, bothRoots()).path, ign);
  // The first folder holding the model wins, the gz one first (fuelCacheRoots()).
  const fs::path gz = model(gz_root_, "fuel.gazebosim.org", "openrobotics", "ambulance", "2");
  EXPECT_EQ(resolveFuelUri(AMBULANCE, bothRoots()).path, gz);
  // A version the first folder lacks is found in the next.
  EXPECT_EQ(resolveFuelUri(AMBULANCE + "/3", bothRoots()).path, ign);
}

TEST_F(FuelCache, EnvironmentPrecedence)
{
  const fs::path gz_env = dir_ / "gz_env";
  const fs::path in_env = model(gz_env, "fuel.gazebosim.org", "openrobotics", "ambulance", "1");
  model(gz_root_, "fuel.gazebosim.org", "openrobotics", "ambulance", "5");
  // GZ_FUEL_CACHE_PATH replaces ~/.gz/fuel: its version 1, although ~/.gz/fuel holds 5.
  const std::vector<fs::path> roots =
      fuelCacheRoots(environment({ { "HOME", home_.string() }, { "GZ_FUEL_CACHE_PATH", gz_env.string() } }));
  EXPECT_EQ(resolveFuelUri(AMBULANCE, roots).path, in_env);
  EXPECT_EQ(resolveFuelUri(AMBULANCE, fuelCacheRoots(environment({ { "HOME", home_.string() } }))).version, 5u);
}

TEST_F(FuelCache, OwnerAndNameInAnyCaseTheHostAsWritten)
{
  // ModelsInServer() lowercases the folder names too (SetOwner, SetName), so a copy made by hand
  // in another case is found, by a URI in any case.
  const fs::path dir = model(gz_root_, "fuel.gazebosim.org", "OpenRobotics", "Ambulance", "1");
  EXPECT_EQ(resolveFuelUri("https://fuel.gazebosim.org/1.0/openrobotics/models/AMBULANCE", bothRoots()).path, dir);
  EXPECT_EQ(resolveFuelUri(AMBULANCE, bothRoots()).path, dir);
  // The host names its folder as written (uriToPath()): on a case-sensitive file system another
  // spelling is another folder.
  const detail::FuelResolution host =
      resolveFuelUri("https://Fuel.GazeboSim.org/1.0/OpenRobotics/models/Ambulance", bothRoots());
  EXPECT_FALSE(host.found());
  EXPECT_NE(host.reason.find("looked for Fuel.GazeboSim.org/openrobotics/models/ambulance/<highest version> in"),
            std::string::npos)
      << host.reason;
  // Nothing is percent-decoded: "Rescue%20Randy" is not the folder "rescue randy"
  // (FuelClient_TEST.cc DownloadModel saves "Rescue Randy" as "rescue randy").
  const fs::path randy = model(gz_root_, "fuel.gazebosim.org", "openroboticstest", "rescue randy", "2");
  EXPECT_EQ(resolveFuelUri("https://fuel.gazebosim.org/1.0/openroboticstest/models/Rescue Randy", bothRoots()).path,
            randy);
  EXPECT_FALSE(
      resolveFuelUri("https://fuel.gazebosim.org/1.0/openroboticstest/models/Rescue%20Randy", bothRoots()).found());
}

TEST_F(FuelCache, OldHostHasItsOwnFolder)
{
  // No alias: a model downloaded through fuel.ignitionrobotics.org is saved and found under that
  // host's folder (FuelClient_TEST.cc DownloadModel for both hosts, commit 1a7a3b6;
  // LocalCache::MatchingModel() looks in CACHE/uriToPath(URI's server), commit f379bd7).
  const std::string plane = "https://fuel.ignitionrobotics.org/1.0/OpenRobotics/models/Ground Plane";
  const fs::path old_host = model(gz_root_, "fuel.ignitionrobotics.org", "openrobotics", "ground plane", "1");
  EXPECT_EQ(resolveFuelUri(plane, bothRoots()).path, old_host);
  EXPECT_FALSE(resolveFuelUri("https://fuel.gazebosim.org/1.0/OpenRobotics/models/Ground Plane", bothRoots()).found());

  // The other way round the message says where the model is.
  model(gz_root_, "fuel.gazebosim.org", "openrobotics", "ambulance", "1");
  const detail::FuelResolution old_uri =
      resolveFuelUri("https://fuel.ignitionrobotics.org/1.0/OpenRobotics/models/Ambulance", bothRoots());
  EXPECT_FALSE(old_uri.found());
  EXPECT_NE(old_uri.reason.find("; " + (gz_root_ / "fuel.gazebosim.org").string() +
                                " holds it, but Gazebo looks only in the folder of the URI's host;"),
            std::string::npos)
      << old_uri.reason;
}

TEST_F(FuelCache, ServerWithPort)
{
  // uriToPath(): the authority as written up to gz-fuel-tools 8, with ':' as %3A from 9 (sanitizeAuthority()).
  const fs::path old_layout = model(gz_root_, "localhost:8000", "me", "box", "1");
  EXPECT_EQ(resolveFuelUri("http://localhost:8000/1.0/me/models/box", bothRoots()).path, old_layout);
  const fs::path new_layout = model(ign_root_, "localhost%3A8000", "me", "box", "2");
  EXPECT_EQ(resolveFuelUri("http://localhost:8000/1.0/me/models/box/2", bothRoots()).path, new_layout);
}

TEST_F(FuelCache, FileInsideAModel)
{
  // FuelClient::CachedModelFile(): the model's version folder (MatchingModel()), then the path in it.
  model(gz_root_, "fuel.ignitionrobotics.org", "openrobotics", "radio", "3");
  const fs::path v4 = model(gz_root_, "fuel.ignitionrobotics.org", "openrobotics", "radio", "4");
  const std::string radio = "https://fuel.ignitionrobotics.org/1.0/OpenRobotics/models/Radio";
  // The URI gz-sim's examples/worlds/fuel.sdf names, and what FixPaths() writes (model() above).
  const detail::FuelResolution file = resolveFuelUri(radio + "/4/files/meshes/body.obj", bothRoots());
  EXPECT_EQ(file.path, v4 / "meshes/body.obj") << file.reason;
  EXPECT_EQ(file.version_dir, v4);
  EXPECT_EQ(resolveFuelUri(radio + "/tip/files/meshes/body.obj", bothRoots()).path, v4 / "meshes/body.obj");
  EXPECT_EQ(resolveFuelUri(radio + "/3/files/meshes/body.obj", bothRoots()).path,
            gz_root_ / "fuel.ignitionrobotics.org/openrobotics/models/radio/3/meshes/body.obj");

  const detail::FuelResolution gone = resolveFuelUri(radio + "/4/files/meshes/Gone.dae", bothRoots());
  EXPECT_FALSE(gone.found());
  EXPECT_EQ(gone.reason, "version 4 of the model is cached in " + v4.string() + ", without 'meshes/Gone.dae'");
  EXPECT_EQ(resolveFuelUri(radio + "/4/files/", bothRoots()).reason, "the URI names no file after files/");
  // map_builder's choice (fuel_cache.h): never outside the model's folder.
  const detail::FuelResolution escape = resolveFuelUri(radio + "/4/files/../3/model.sdf", bothRoots());
  EXPECT_FALSE(escape.found());
  EXPECT_EQ(escape.reason, "the file path '../3/model.sdf' leaves the model's folder " + v4.string());
}

TEST_F(FuelCache, World)
{
  // LocalCachePrivate::WorldsInServer(): every version folder counts, model.config or not.
  const fs::path world = gz_root_ / "fuel.gazebosim.org/openrobotics/worlds/empty/2";
  write(world / "empty.sdf", "<sdf version=\"1.6\"><world name=\"empty\"/></sdf>\n");
  EXPECT_EQ(resolveFuelUri("https://fuel.gazebosim.org/1.0/OpenRobotics/worlds/Empty", bothRoots()).path, world);
  EXPECT_EQ(
      resolveFuelUri("https://fuel.gazebosim.org/1.0/OpenRobotics/worlds/Empty/2/files/empty.sdf", bothRoots()).path,
      world / "empty.sdf");
  // A model URI does not find a world of that name.
  EXPECT_FALSE(resolveFuelUri("https://fuel.gazebosim.org/1.0/OpenRobotics/models/Empty", bothRoots()).found());
}

TEST_F(FuelCache, NonFuelUriIsUntouched)
{
  model(gz_root_, "fuel.gazebosim.org", "openrobotics", "ambulance", "1");
  for (const std::string uri : { "model://ambulance", "meshes/body.obj", "https://example.com/ambulance.dae" })
  {
    EXPECT_FALSE(parseFuelUri(uri)) << uri;
    const detail::FuelResolution resolution = resolveFuelUri(uri, bothRoots());
    EXPECT_FALSE(resolution.found()) << uri;
    EXPECT_EQ(resolution.reason.rfind("not a Fuel URI: ", 0), 0u) << resolution.reason;
  }
}

TEST_F(FuelCache, MissingModelMessage)
{
  const std::string expected =
      "not in the Fuel cache: looked for fuel.gazebosim.org/openrobotics/models/ambulance/"
      "<highest version> in " +
      gz_root_.string() + ", " + ign_root_.string() +
      "; nothing is downloaded: `gz fuel download -u "
      "\"https://fuel.gazebosim.org/1.0/OpenRobotics/models/Ambulance\"` (`ign fuel download` "
      "with Ignition) downloads it";
  EXPECT_EQ(resolveFuelUri(AMBULANCE, bothRoots()).reason, expected);
  try
  {
    detail::requireFuelPath(AMBULANCE, bothRoots());
    ADD_FAILURE() << "no ModelLoadError";
  }
  catch (const ModelLoadError& error)
  {
    EXPECT_EQ(std::string(error.what()), "Fuel URI '" + AMBULANCE + "' cannot be resolved (" + expected + ")");
  }
  // No cache folder at all.
  EXPECT_EQ(resolveFuelUri(AMBULANCE, {})
                .reason.find("in (no Fuel cache folder: HOME, GZ_FUEL_CACHE_PATH and IGN_FUEL_CACHE_PATH are unset);"),
            std::string("not in the Fuel cache: looked for fuel.gazebosim.org/openrobotics/models/ambulance/"
                        "<highest version> ")
                .size());
}

}  // namespace
}  // namespace map_builder::core
