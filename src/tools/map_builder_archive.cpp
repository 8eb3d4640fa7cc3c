// map_builder_archive: inspects and validates `.map` probability archives (doc/contract.md section 5)
// without a roscore.

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <limits>
#include <string>
#include <vector>

#include "map_builder/io/probability_archive.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"

namespace
{
using map_builder::core::ArchiveError;
using map_builder::core::formatFullPrecision;
using map_builder::core::ProbabilityArchive;

constexpr int EXIT_OK = 0;
constexpr int EXIT_BAD_ARCHIVE = 1;
constexpr int EXIT_USAGE = 2;

const char* const USAGE =
    "usage: map_builder_archive list DIR\n"
    "       map_builder_archive show FILE\n"
    "       map_builder_archive check FILE\n"
    "       map_builder_archive --help\n"
    "\n"
    "Inspects probability archives (.map files) written by map_builder's map_output service.\n"
    "\n"
    "  list DIR    one line per .map file directly in DIR: file, model, time, grid, cell count and\n"
    "              min/mean/max probability; a bad file is listed with its fault\n"
    "  show FILE   every header field and a summary of the probabilities\n"
    "  check FILE  validates FILE: prints \"OK ...\" or the fault on stderr\n"
    "\n"
    "Exit status: 0 all archives valid, 1 a bad or unreadable archive, 2 usage error.\n";

struct Summary
{
  double min = 0.0;
  double mean = 0.0;
  double max = 0.0;
  std::uint64_t above_half = 0;
};

Summary summarize(const std::vector<double>& probability)
{
  Summary summary;
  if (probability.empty())
    return summary;
  summary.min = std::numeric_limits<double>::infinity();
  summary.max = -std::numeric_limits<double>::infinity();
  long double sum = 0.0L;  // long double: 5e8 values summed in double would lose digits
  for (double p : probability)
  {
    summary.min = std::min(summary.min, p);
    summary.max = std::max(summary.max, p);
    sum += p;
    summary.above_half += p > 0.5 ? 1 : 0;
  }
  summary.mean = double(sum / (long double)probability.size());
  return summary;
}

std::string gridShape(const ProbabilityArchive& archive)
{
  return std::to_string(archive.spec.nx()) + " x " + std::to_string(archive.spec.ny()) + " x " +
         std::to_string(archive.spec.nz());
}

int finish(int status)
{
  std::cout.flush();
  if (!std::cout)
  {
    std::cerr << "map_builder_archive: cannot write to standard output\n";
    return EXIT_BAD_ARCHIVE;
  }
  return status;
}

int listCommand(const std::string& directory)
{
  std::vector<std::string> paths;
  try
  {
    paths = map_builder::core::listArchives(directory);
  }
  catch (const ArchiveError& e)
  {
    std::cerr << e.what() << "\n";
    return EXIT_BAD_ARCHIVE;
  }
  if (paths.empty())
    std::cout << "no .map archives in '" << directory << "'\n";
  int status = EXIT_OK;
  for (const std::string& path : paths)
  {
    const std::string file = std::filesystem::path(path).filename().string();
    try
    {
      const ProbabilityArchive archive = map_builder::core::readArchive(path);
      const Summary s = summarize(archive.probability);
      std::cout << file << "  model " << archive.model_name << "  " << archive.time.toString() << "  "
                << archive.spec.toString() << "  " << archive.probability.size() << " cells  probability min " << s.min
                << " mean " << s.mean << " max " << s.max << "\n";
    }
    catch (const ArchiveError& e)
    {
      std::cout << file << "  BAD: " << e.what() << "\n";
      status = EXIT_BAD_ARCHIVE;
    }
  }
  return finish(status);
}

int showCommand(const std::string& path)
{
  ProbabilityArchive archive;
  std::uintmax_t bytes = 0;
  try
  {
    archive = map_builder::core::readArchive(path);
    bytes = std::filesystem::file_size(path);
  }
  catch (const ArchiveError& e)
  {
    std::cerr << e.what() << "\n";
    return EXIT_BAD_ARCHIVE;
  }
  catch (const std::filesystem::filesystem_error& e)
  {
    std::cerr << e.what() << "\n";
    return EXIT_BAD_ARCHIVE;
  }
  const Summary s = summarize(archive.probability);
  const map_builder::core::GridSpec& spec = archive.spec;
  std::cout << std::left;
  auto field = [](const char* name) -> std::ostream& { return std::cout << std::setw(18) << name; };
  field("file") << path << "\n";
  field("bytes") << bytes << "\n";
  field("model name") << archive.model_name << "\n";
  field("time") << archive.time.toString() << "\n";
  field("origin_x") << formatFullPrecision(spec.origin_x) << "\n";
  field("origin_y") << formatFullPrecision(spec.origin_y) << "\n";
  field("origin_z") << formatFullPrecision(spec.origin_z) << "\n";
  field("grid_size") << formatFullPrecision(spec.grid_size) << "\n";
  field("grid_number_x") << spec.grid_number_x << "\n";
  field("grid_number_y") << spec.grid_number_y << "\n";
  field("grid_number_z_hi") << spec.grid_number_z_hi << "\n";
  field("grid_number_z_lo") << spec.grid_number_z_lo << "\n";
  field("cells") << archive.probability.size() << " (" << gridShape(archive) << ")\n";
  field("cells > 0.5") << s.above_half << "\n";
  field("min / mean / max") << s.min << " / " << s.mean << " / " << s.max << "\n";
  return finish(EXIT_OK);
}

int checkCommand(const std::string& path)
{
  try
  {
    const ProbabilityArchive archive = map_builder::core::readArchive(path);
    std::cout << "OK " << path << ": model " << archive.model_name << ", " << archive.time.toString() << ", "
              << gridShape(archive) << " grid, " << archive.probability.size() << " cells\n";
  }
  catch (const ArchiveError& e)
  {
    std::cerr << e.what() << "\n";
    return EXIT_BAD_ARCHIVE;
  }
  return finish(EXIT_OK);
}

int usageError(const std::string& reason)
{
  std::cerr << "map_builder_archive: " << reason << "\n"
            << "usage: map_builder_archive list DIR | show FILE | check FILE   (--help for details)\n";
  return EXIT_USAGE;
}

}  // namespace

int main(int argc, char** argv)
{
  std::vector<std::string> args(argv + 1, argv + argc);
  if (std::find_if(args.begin(), args.end(), [](const std::string& a) { return a == "--help" || a == "-h"; }) !=
      args.end())
  {
    std::cout << USAGE;
    return finish(EXIT_OK);
  }
  if (args.empty())
    return usageError("no command given");
  const std::string& command = args[0];
  if (command != "list" && command != "show" && command != "check")
    return usageError("unknown command '" + command + "'");
  if (args.size() != 2)
    return usageError("'" + command + "' takes exactly one argument, got " + std::to_string(args.size() - 1));
  if (command == "list")
    return listCommand(args[1]);
  if (command == "show")
    return showCommand(args[1]);
  return checkCommand(args[1]);
}
