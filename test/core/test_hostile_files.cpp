// Files that are no files, and files built to exhaust the loaders. A FIFO, a socket or a device
// named where a model, an included SDF file, a model.config, a mesh or a heightmap is expected is
// refused by type before anything opens it (opening a FIFO blocks until a writer comes); an
// <include> with an empty <uri> is refused with its line (sdformat 12 throws std::logic_error on
// it). Generated SDF and URDF files beyond the bounds of doc/gazebo_worlds.md ("Limits") -- include
// chains, cycles and fan-outs, megabyte values, huge files, deep nesting, URDF link chains -- are
// refused with the file, the place and the bound, before a parser reads them, and no message
// quotes a value whole. Each load runs in a child process with a time limit and at most 1 GiB more
// address space than it started with, so a regression fails the test (a hang, a crash, or a
// std::bad_alloc in the outcome) instead of stalling or swapping the suite.

#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fstream>
#include <functional>
#include <new>
#include <stdexcept>
#include <string>

#include "loaders/internal/loaders_internal.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/util/errors.h"
#include "sdf_test_helpers.h"
#include "test_helpers.h"

namespace map_builder::core::test
{
namespace
{
/// Address space a child may take beyond what it inherits: a load that needs more fails with std::bad_alloc.
constexpr rlim_t CHILD_EXTRA_ADDRESS_SPACE = rlim_t(1) << 30;

/// Caps this process's address space at its present size plus CHILD_EXTRA_ADDRESS_SPACE.
void limitAddressSpace()
{
  std::ifstream statm("/proc/self/statm");
  unsigned long long pages = 0;
  statm >> pages;
  const rlim_t limit = rlim_t(pages) * rlim_t(sysconf(_SC_PAGESIZE)) + CHILD_EXTRA_ADDRESS_SPACE;
  const rlimit bound{ limit, limit };
  setrlimit(RLIMIT_AS, &bound);
}

/// What loading `path` ends with: "loaded: <warnings joined>" (with `describe`'s text of the
/// model, if given, after "loaded") or "error: <message>", "hung" when it takes over 20 s (the
/// child is killed), or "" when the child died without a word (a crash).
std::string loadInChild(const std::string& path, const std::function<std::string(const LoadedModel&)>& describe = {})
{
  int fds[2];
  if (pipe(fds) != 0)
    return "pipe failed";
  const pid_t child = fork();
  if (child == 0)
  {
    close(fds[0]);
    limitAddressSpace();
    std::string outcome;
    try
    {
      const LoadedModel model = loadModel(path);
      outcome = "loaded" + (describe ? " " + describe(model) : std::string()) + ":";
      for (const std::string& warning : model.warnings)
        outcome += " " + warning;
    }
    catch (const std::exception& e)
    {
      outcome = std::string("error: ") + e.what();
    }
    const ssize_t ignored = write(fds[1], outcome.data(), outcome.size());
    (void)ignored;
    _exit(0);
  }
  close(fds[1]);
  std::string outcome;
  pollfd readable{ fds[0], POLLIN, 0 };
  char buffer[4096];
  for (;;)
  {
    if (poll(&readable, 1, 20000) <= 0)
    {
      kill(child, SIGKILL);
      outcome = "hung";
      break;
    }
    const ssize_t n = read(fds[0], buffer, sizeof(buffer));
    if (n <= 0)
      break;
    outcome.append(buffer, std::size_t(n));
  }
  close(fds[0]);
  int status = 0;
  waitpid(child, &status, 0);
  return outcome;
}

/// The triangle count and the x extent of a loaded model, as "<n> triangles x [lo, hi]".
std::string trianglesAndX(const LoadedModel& model)
{
  const Eigen::AlignedBox3d box = model.mesh.bounds();
  return std::to_string(model.mesh.size()) + " triangles x [" + std::to_string(box.min().x()) + ", " +
         std::to_string(box.max().x()) + "]";
}

/// A static model of one 1 m box, with `inside` in the model.
std::string boxModelWith(const std::string& name, const std::string& inside)
{
  return "<model name=\"" + name +
         "\"><static>true</static><link name=\"l\"><collision name=\"c\"><geometry><box><size>1 1 "
         "1</size></box></geometry></collision></link>" +
         inside + "</model>";
}

/// A chain of `links` URDF links, each 1 m along x from its parent, each with a 0.5 m box.
std::string urdfChain(std::size_t links)
{
  std::string text = "<?xml version=\"1.0\"?>\n<robot name=\"snake\">\n";
  for (std::size_t i = 0; i < links; ++i)
  {
    text += "<link name=\"l" + std::to_string(i) +
            "\"><collision><geometry><box size=\"0.5 0.5 0.5\"/></geometry></collision></link>\n";
    if (i > 0)
      text += "<joint name=\"j" + std::to_string(i) + "\" type=\"fixed\"><parent link=\"l" + std::to_string(i - 1) +
              "\"/><child link=\"l" + std::to_string(i) + "\"/><origin xyz=\"1 0 0\"/></joint>\n";
  }
  return text + "</robot>\n";
}

class HostileFiles : public SdfFiles
{
protected:
  /// An SDF file of one model (`inside` added to it).
  std::string writeModel(const std::string& name, const std::string& inside)
  {
    return write(name + ".sdf",
                 "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\">" + boxModelWith(name, inside) + "</sdf>\n");
  }
  std::string include(const std::string& uri, const std::string& name)
  {
    return "<include><uri>" + uri + "</uri><name>" + name + "</name></include>";
  }

  std::string fifo(const std::string& name)
  {
    const std::string path = dir_ + "/" + name;
    std::filesystem::create_directories(std::filesystem::path(path).parent_path());
    EXPECT_EQ(mkfifo(path.c_str(), 0600), 0) << path;
    return path;
  }
};

TEST_F(HostileFiles, AFifoAsTheModelIsRefusedByType)
{
  const std::string path = fifo("world.world");
  const std::string outcome = loadInChild(path);
  EXPECT_NE(outcome.find("error: Cannot load model \"" + path + "\": it is a FIFO"), std::string::npos) << outcome;
}

TEST_F(HostileFiles, AnIncludedFifoIsRefusedNamingTheInclude)
{
  fifo("pipe.sdf");
  const std::string world = writeWorld("w.world", "<include><uri>pipe.sdf</uri></include>");
  const std::string outcome = loadInChild(world);
  EXPECT_NE(outcome.find("line 4: <include> uri 'pipe.sdf' names " + dir_ + "/pipe.sdf: it is a FIFO"),
            std::string::npos)
      << outcome;
}

TEST_F(HostileFiles, AFifoModelConfigIsRefused)
{
  fifo("models/trap/model.config");
  const ScopedEnv models("GAZEBO_MODEL_PATH", dir_ + "/models");
  const std::string world = writeWorld("w.world", "<include><uri>model://trap</uri></include>");
  const std::string outcome = loadInChild(world);
  EXPECT_NE(outcome.find("whose model.config is a FIFO"), std::string::npos) << outcome;
}

TEST_F(HostileFiles, AFifoMeshIsLeftOutWithAWarning)
{
  fifo("meshes/pipe.obj");
  const std::string world = writeWorld(
      "w.world", boxModel("floor", "0 0 0 0 0 0", "4 4 0.1") +
                     "<model name=\"m\"><static>true</static><link name=\"l\"><collision name=\"c\"><geometry><mesh>"
                     "<uri>meshes/pipe.obj</uri></mesh></geometry></collision></link></model>");
  const std::string outcome = loadInChild(world);
  EXPECT_EQ(outcome.rfind("loaded:", 0), 0u) << outcome;
  EXPECT_NE(outcome.find("mesh uri 'meshes/pipe.obj' cannot be read"), std::string::npos) << outcome;
  EXPECT_NE(outcome.find("it is a FIFO"), std::string::npos) << outcome;
}

TEST_F(HostileFiles, AFifoHeightmapIsRefused)
{
  fifo("terrain.png");
  const std::string world =
      writeWorld("w.world",
                 "<model name=\"t\"><static>true</static><link name=\"l\"><collision name=\"c\"><geometry><heightmap>"
                 "<uri>terrain.png</uri><size>10 10 2</size></heightmap></geometry></collision></link></model>");
  const std::string outcome = loadInChild(world);
  EXPECT_NE(outcome.find("it is a FIFO"), std::string::npos) << outcome;
  EXPECT_EQ(outcome.find("hung"), std::string::npos);
}

TEST_F(HostileFiles, AnEmptyIncludeUriIsRefusedWithItsLine)
{
  const std::string world =
      writeWorld("w.world", boxModel("floor", "0 0 0 0 0 0", "4 4 0.1") + "<include>\n<uri></uri>\n</include>");
  const std::string outcome = loadInChild(world);
  EXPECT_NE(outcome.find("error: Cannot load model \"" + world + "\": line 5: <include> has an empty <uri>"),
            std::string::npos)
      << outcome;
}

TEST_F(HostileFiles, ADeviceIsRefusedByType)
{
  const std::string outcome = loadInChild("/dev/zero");
  EXPECT_NE(outcome.find("error: Cannot load model \"/dev/zero\": it is a device"), std::string::npos) << outcome;
}

// ------------------------------------------------------------------- includes: depth, cycles, count

TEST_F(HostileFiles, IncludesNestedBeyondTheBoundAreRefusedNamingTheChain)
{
  // 600 models, each including the next: sdformat took 6.7 GB before it finished.
  for (int i = 0; i < 600; ++i)
    writeModel("m" + std::to_string(i), i + 1 < 600 ? include("m" + std::to_string(i + 1) + ".sdf", "n") : "");
  const std::string world = writeWorld("w.world", include("m0.sdf", "top"));
  const std::string outcome = loadInChild(world);
  EXPECT_EQ(
      outcome.rfind("error: Cannot load model \"" + world + "\": its <include>s nest more than 32 levels deep", 0), 0u)
      << outcome;
  // The chain: the world, m0 ... m32 (33 levels), its middle left out.
  EXPECT_NE(outcome.find(": " + world + " -> " + dir_ + "/m0.sdf -> " + dir_ + "/m1.sdf -> ... (28 more) -> " + dir_ +
                         "/m30.sdf -> " + dir_ + "/m31.sdf -> " + dir_ + "/m32.sdf"),
            std::string::npos)
      << outcome;
  EXPECT_LT(outcome.size(), 1000u);
}

TEST_F(HostileFiles, IncludesExactlyAtTheDepthBoundPassIt)
{
  // 32 levels pass the bound: the last file's own fault is what is reported (found before sdformat reads anything).
  for (int i = 0; i < 32; ++i)
    writeModel("m" + std::to_string(i),
               include(i + 1 < 32 ? "m" + std::to_string(i + 1) + ".sdf" : "nowhere.sdf", "n"));
  const std::string world = writeWorld("w.world", include("m0.sdf", "top"));
  const std::string outcome = loadInChild(world);
  EXPECT_NE(outcome.find(dir_ + "/m31.sdf line 2: <include> uri 'nowhere.sdf' cannot be resolved"), std::string::npos)
      << outcome;
  EXPECT_EQ(outcome.find("levels deep"), std::string::npos) << outcome;
}

TEST_F(HostileFiles, AnIncludeCycleIsRefusedNamingTheCycle)
{
  const std::string a = writeModel("a", include("b.sdf", "b"));
  const std::string b = writeModel("b", include("a.sdf", "a_again"));
  const std::string world = writeWorld("w.world", include("a.sdf", "a"));
  const std::string outcome = loadInChild(world);
  EXPECT_EQ(outcome, "error: Cannot load model \"" + world +
                         "\": its <include>s form a cycle (sdformat would read them without end): " + a + " -> " + b +
                         " -> " + a);
}

TEST_F(HostileFiles, IncludesThatMultiplyAreCountedAndRefused)
{
  // d0 includes d1 twice, d1 includes d2 twice, ... d10 includes d11 twice: with the world's own
  // include, sdformat would read 1 + 2 + 4 + ... + 2048 = 4095 files (d11 2048 times), nesting
  // only 12 deep. The most come from d10: its 2 includes, d10 being read 1024 times.
  for (int i = 0; i < 12; ++i)
  {
    const std::string next = "d" + std::to_string(i + 1) + ".sdf";
    writeModel("d" + std::to_string(i), i < 11 ? include(next, "first") + include(next, "second") : "");
  }
  const std::string world = writeWorld("w.world", include("d0.sdf", "d"));
  const std::string outcome = loadInChild(world);
  EXPECT_EQ(outcome, "error: Cannot load model \"" + world +
                         "\": its <include>s make sdformat read 4095 included files (each include counted as often "
                         "as the file holding it is read), more than the 1024 map_builder lets it read (each takes "
                         "about 2.5 MB and 50 ms); 2048 come from the 2 <include>s of " +
                         dir_ + "/d10.sdf, read 1024 times");
}

TEST_F(HostileFiles, ShallowIncludesStillLoad)
{
  // A world -> a -> b -> c, as the AWS worlds nest: three boxes.
  writeModel("c", "");
  writeModel("b", include("c.sdf", "c"));
  writeModel("a", include("b.sdf", "b"));
  const std::string outcome = loadInChild(writeWorld("w.world", include("a.sdf", "a")), trianglesAndX);
  EXPECT_EQ(outcome, "loaded 36 triangles x [-0.500000, 0.500000]:");
}

// ------------------------------------------------------------------------------- values and files

TEST_F(HostileFiles, AValueOverTheBoundIsRefusedWithItsElementAndLineNotQuoted)
{
  const std::string pose(2 << 20, '1');
  const std::string world = writeWorld("w.world", "<model name=\"m\">\n<pose>" + pose + "</pose></model>");
  const std::string outcome = loadInChild(world);
  EXPECT_EQ(outcome, "error: Cannot load model \"" + world +
                         "\": line 5: the text of <pose> is 2097152 bytes, over the 1 MiB (1048576 bytes) that "
                         "map_builder reads of one XML value");
  // An attribute, in an included file.
  const std::string name(3 << 20, 'n');
  const std::string model =
      write("big.sdf", "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\">\n<model name=\"" + name + "\"/></sdf>\n");
  const std::string outer = writeWorld("outer.world", include("big.sdf", "big"));
  const std::string included = loadInChild(outer);
  EXPECT_EQ(included, "error: Cannot load model \"" + outer + "\": the included file " + model +
                          ": line 3: the value of attribute 'name' of <model> is 3145728 bytes, over the 1 MiB "
                          "(1048576 bytes) that map_builder reads of one XML value");
}

TEST_F(HostileFiles, AFileOverTheSizeBoundIsRefusedReadingOnlyItsStart)
{
  // 68 comments of 1 MB each: no value over 1 MiB, but 68 MB, over 64 MiB.
  std::string text = "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\"><world name=\"w\">\n";
  for (int c = 0; c < 68; ++c)
    text += "<!--" + std::string(1000000 - 8, 'c') + "-->\n";
  text += boxModelWith("m", "") + "</world></sdf>\n";
  const std::string world = write("big.world", text);
  const std::string outcome = loadInChild(world);
  EXPECT_EQ(outcome, "error: Cannot load model \"" + world + "\": the file is " + std::to_string(text.size()) +
                         " bytes, over the 64 MiB (67108864 bytes) that map_builder reads of one XML file");
  std::filesystem::remove(world);
}

TEST_F(HostileFiles, TooManyElementsAreRefusedAtTheFirstOneOver)
{
  std::string many;
  for (int e = 0; e < 1000000; ++e)
    many += "<a/>";
  // sdf, world and 999 998 <a>: the next <a> is the 1000001st element.
  const std::string world = writeWorld("w.world", many);
  const std::string outcome = loadInChild(world);
  EXPECT_EQ(outcome, "error: Cannot load model \"" + world +
                         "\": line 4: element <a>, one more than the 1000000 elements map_builder reads of one file");
}

TEST_F(HostileFiles, NestingDeeperThanTinyxml2ReadsIsRefusedWithTheLine)
{
  // <sdf> and <world> are 2 levels: 96 more <a> are 98, the deepest tinyxml2 9 reads.
  const auto nested = [](int levels)
  {
    std::string text;
    for (int i = 0; i < levels; ++i)
      text = "<a>" + text + "</a>";
    return text;
  };
  const std::string deepest = writeWorld("ok.world", boxModelWith("m", "") + nested(96));
  EXPECT_EQ(loadInChild(deepest).rfind("loaded", 0), 0u) << loadInChild(deepest);
  const std::string deeper = writeWorld("deep.world", boxModelWith("m", "") + nested(97));
  EXPECT_EQ(loadInChild(deeper), "error: Cannot load model \"" + deeper +
                                     "\": line 4: element <a>, nested 99 levels deep, more than the 98 levels "
                                     "map_builder reads");
}

TEST_F(HostileFiles, SdformatsWordsForAValueAreClipped)
{
  // Under the bound, but sdformat quotes the value whole: "Unable to set value [xxx...] for key [pose]".
  const std::string value(500000, 'x');
  const std::string world = writeWorld("w.world", "<model name=\"m\"><pose>" + value + "</pose></model>");
  const std::string outcome = loadInChild(world);
  EXPECT_EQ(outcome.rfind("error: Cannot load model \"" + world + "\": the SDF is not valid", 0), 0u) << outcome.size();
  EXPECT_NE(outcome.find(std::string(128, 'x') + "... (500000 bytes)"), std::string::npos) << outcome.substr(0, 2000);
  EXPECT_LT(outcome.size(), 3000u);
  // A tolerated one: the warning is clipped too.
  const std::string friction =
      writeWorld("f.world",
                 "<model name=\"m\"><static>true</static><link name=\"l\"><collision name=\"c\"><geometry>"
                 "<box><size>1 1 1</size></box></geometry><surface><friction><ode><mu>" +
                     value + "</mu></ode></friction></surface></collision></link></model>");
  const std::string tolerated = loadInChild(friction);
  EXPECT_EQ(tolerated.rfind("loaded:", 0), 0u) << tolerated.substr(0, 2000);
  EXPECT_NE(tolerated.find("Unable to set value [" + std::string(128, 'x') + "... (50000"), std::string::npos)
      << tolerated.substr(0, 2000);
  EXPECT_LT(tolerated.size(), 3000u);
}

// ------------------------------------------------------------------------------------- model folders

TEST_F(HostileFiles, AModelConfigThatIsNoXmlIsSaidToBeUnreadable)
{
  write("models/junk/model.config", "garbage \x01 not <<< xml");
  write("models/junk/model.sdf", "<sdf version=\"1.6\">" + boxModelWith("j", "") + "</sdf>");
  write("models/bare/model.sdf", "<sdf version=\"1.6\">" + boxModelWith("b", "") + "</sdf>");
  const ScopedEnv models("GAZEBO_MODEL_PATH", dir_ + "/models");
  const std::string world = writeWorld("w.world", "<include><uri>model://junk</uri></include>");
  // sdformat would say the folder "does not contain a model.config file".
  const std::string junk = loadInChild(world);
  EXPECT_EQ(junk.rfind("error: Cannot load model \"" + world +
                           "\": line 4: <include> uri 'model://junk' names the model folder " + dir_ +
                           "/models/junk, whose model.config cannot be used: Error parsing XML in file [" + dir_ +
                           "/models/junk/model.config]: Error=XML_ERROR_",
                       0),
            0u)
      << junk;
  const std::string bare = writeWorld("b.world", "<include><uri>model://bare</uri></include>");
  const std::string outcome = loadInChild(bare);
  EXPECT_NE(outcome.find("names the model folder " + dir_ +
                         "/models/bare, which has no model.config: Could not find "
                         "model.config or manifest.xml in [" +
                         dir_ + "/models/bare]"),
            std::string::npos)
      << outcome;
}

// ------------------------------------------------------------------------------------------------ URDF

TEST_F(HostileFiles, AUrdfChainDeeperThanTheBoundIsRefusedWithoutACrash)
{
  // 20 000 links, each the child of the one before: the recursive link walk overflowed the stack.
  const std::string path = write("snake.urdf", urdfChain(20000));
  EXPECT_EQ(loadInChild(path), "error: Cannot load model \"" + path +
                                   "\": its link tree is 20000 levels deep (from link 'l0' to 'l19999'), more than the "
                                   "10000 levels that map_builder lets urdfdom read (urdfdom frees the links "
                                   "recursively, one call per level)");
}

TEST_F(HostileFiles, AUrdfChainAtTheBoundLoadsEveryLinkInPlace)
{
  // 10 000 links 1 m apart: 12 triangles each, the last box centred at x = 9999.
  const std::string path = write("snake.urdf", urdfChain(10000));
  EXPECT_EQ(loadInChild(path, trianglesAndX), "loaded 120000 triangles x [-0.250000, 9999.250000]:");
}

TEST_F(HostileFiles, AUrdfNestedDeeperThanTinyXmlCanRecurseIsRefused)
{
  // TinyXML (urdfdom's reader) recurses once per level: 200 000 levels crashed it.
  std::string deep = "<robot name=\"r\"><link name=\"l\"/>\n";
  for (int i = 0; i < 200000; ++i)
    deep += "<a>";
  const std::string path = write("deep.urdf", deep + "</robot>");
  EXPECT_EQ(loadInChild(path), "error: Cannot load model \"" + path +
                                   "\": line 2: element <a>, nested 99 levels deep, more than the 98 levels "
                                   "map_builder reads");
}

TEST_F(HostileFiles, UrdfDomsWordsForAValueAreClipped)
{
  const std::string value(500000, 'x');
  const std::string path =
      write("r.urdf", "<robot name=\"r\"><link name=\"l\"><collision><origin xyz=\"1 1 " + value +
                          "\"/><geometry><box size=\"1 1 1\"/></geometry></collision></link></robot>");
  const std::string outcome = loadInChild(path);
  EXPECT_EQ(outcome.rfind("error: Cannot load model \"" + path + "\": it is not a URDF urdfdom can read: ", 0), 0u)
      << outcome.substr(0, 2000);
  // console_bridge itself keeps the first 1024 bytes of a message; of those, the value's part is clipped.
  EXPECT_NE(outcome.find("Unable to parse component [" + std::string(128, 'x') + "... ("), std::string::npos)
      << outcome.substr(0, 2000);
  EXPECT_LT(outcome.size(), 3000u);
}

TEST_F(HostileFiles, AUrdfTooLargeForSdformatsConverterIsRefusedInAWorld)
{
  // sdformat's converter took 3.4 GB and 40 s for 2000 links; map_builder's own URDF loader reads them.
  const std::string urdf = write("big.urdf", urdfChain(1001));
  const std::string world = writeWorld("w.world", "<include><uri>big.urdf</uri></include>");
  EXPECT_EQ(loadInChild(world),
            "error: Cannot load model \"" + world + "\": line 4: <include> uri 'big.urdf' names the URDF " + urdf +
                ": it has 1001 links, more than the 1000 of a URDF that map_builder lets sdformat convert (about 1.7 "
                "MB and 20 ms each); map_builder's own URDF loader reads larger ones: load the file on its own "
                "(map_model, or one of map_models with its pose)");
  EXPECT_EQ(loadInChild(urdf, trianglesAndX), "loaded 12012 triangles x [-0.250000, 1000.250000]:");
}

// -------------------------------------------------------------------------------- the loader boundary

TEST(LoaderBoundary, EveryExceptionBecomesAModelLoadErrorNamingTheFile)
{
  const auto outcome = [](const std::function<void()>& load)
  {
    try
    {
      detail::atLoaderBoundary("w.world", "sdformat 12", load);
    }
    catch (const ModelLoadError& e)
    {
      return std::string(e.what());
    }
    catch (...)
    {
      return std::string("another exception");
    }
    return std::string("no exception");
  };
  // sdformat 12 builds a std::string from a null pointer for an empty <uri>.
  EXPECT_EQ(outcome([] { throw std::logic_error("basic_string: construction from null is not valid"); }),
            "Cannot load model \"w.world\": sdformat 12 stopped with std::logic_error: basic_string: construction "
            "from null is not valid");
  EXPECT_EQ(outcome([] { throw std::out_of_range(std::string(5000, 'k')); }),
            "Cannot load model \"w.world\": sdformat 12 stopped with std::out_of_range: " + std::string(128, 'k') +
                "... (5000 bytes)");
  EXPECT_EQ(outcome([] { throw std::bad_alloc(); }),
            "Cannot load model \"w.world\": out of memory while sdformat 12 read it (std::bad_alloc)");
  EXPECT_EQ(outcome([] { throw ParameterError("a core error"); }), "Cannot load model \"w.world\": a core error");
  EXPECT_EQ(outcome([] { throw ModelLoadError("Cannot load model \"x\": kept"); }), "Cannot load model \"x\": kept");
  EXPECT_EQ(outcome([] { throw 42; }),
            "Cannot load model \"w.world\": sdformat 12 stopped with an exception of unknown type");
  EXPECT_EQ(outcome([] {}), "no exception");
}

}  // namespace
}  // namespace map_builder::core::test
