// Files that are no files: a FIFO, a socket or a device named where a model, an included SDF file,
// a model.config, a mesh or a heightmap is expected is refused by type before anything opens it
// (opening a FIFO blocks until a writer comes); an <include> with an empty <uri> is refused with
// its line (sdformat 12 throws std::logic_error on it). Each load runs in a child process with a
// time limit, so a regression fails the test instead of hanging the suite.

#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <string>

#include "map_builder/loaders/model_loader.h"
#include "map_builder/util/errors.h"
#include "sdf_test_helpers.h"
#include "test_helpers.h"

namespace map_builder::core::test
{
namespace
{
/// What loading `path` ends with: "loaded: <warnings joined>" or "error: <message>", or "hung"
/// when it takes over 20 s (the child is killed).
std::string loadInChild(const std::string& path)
{
  int fds[2];
  if (pipe(fds) != 0)
    return "pipe failed";
  const pid_t child = fork();
  if (child == 0)
  {
    close(fds[0]);
    std::string outcome;
    try
    {
      const LoadedModel model = loadModel(path);
      outcome = "loaded:";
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

class HostileFiles : public SdfFiles
{
protected:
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
  // Named in its world, as every other heightmap fault is.
  EXPECT_NE(outcome.find("Cannot load model \"" + world + "\": model 't' link 'l' collision 'c': heightmap uri"),
            std::string::npos)
      << outcome;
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

}  // namespace
}  // namespace map_builder::core::test
