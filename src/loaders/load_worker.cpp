// The load worker (load_worker.h): the parent's side (the request, the run, the reply read back into
// a model or an error) and the worker's (limits, the load, the reply).
//
// The request goes to the worker's standard input, the reply comes back on its standard output as
// records: a tag byte, a length (u64) and the payload. `R` is a file the load opens (written before
// it opens it, so that a worker that dies names the file it died in), `O` says an allocation failed,
// `P` is its peak resident memory, and the last record is `M` (the packed model) or `E` (an error's
// kind and message).

#include "map_builder/loaders/load_worker.h"

#include <dlfcn.h>
#include <fcntl.h>
#include <malloc.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <new>
#include <optional>
#include <thread>

#include "loaders/internal/load_cache_entry.h"
#include "loaders/internal/load_inputs.h"
#include "loaders/internal/scene_assembly.h"
#include "map_builder/io/loaded_model_codec.h"
#include "map_builder/util/byte_io.h"
#include "map_builder/util/errors.h"
#include "map_builder/util/number_format.h"
#include "map_builder/util/subprocess.h"
#include "map_builder/util/text.h"
#include "map_builder/util/timing.h"

namespace map_builder::core
{
namespace
{
constexpr char REQUEST_MAGIC[4] = { 'M', 'B', 'L', 'R' };
constexpr std::uint32_t REQUEST_VERSION = 1;
constexpr const char* WORKER_PROGRAM = "map_builder_load_worker";
/// A request larger than this is no request (file names and patterns only).
constexpr std::size_t MAX_REQUEST_BYTES = std::size_t(64) << 20;

enum class ErrorKind : std::uint32_t
{
  MODEL_LOAD = 0,
  PARAMETER = 1,
  OTHER = 2,
};

// ------------------------------------------------------------------------------------ the request

struct LoadRequest
{
  std::vector<SceneEntry> entries;
  ModelLoadOptions options;
  std::string scene_name;
  LoadCacheSettings cache;
  std::string cache_identity;  ///< the parent's detail::loadCacheIdentity()
};

std::string encodeRequest(const LoadRequest& request)
{
  std::string bytes(REQUEST_MAGIC, sizeof(REQUEST_MAGIC));
  ByteWriter out(bytes);
  out.u32(REQUEST_VERSION);
  out.u64(request.entries.size());
  for (const SceneEntry& entry : request.entries)
  {
    out.string(entry.file);
    for (double value : entry.placement.pose)
      out.f64(value);
    out.f64(entry.placement.scale);
  }
  out.strings(request.options.exclude_models);
  out.u32(request.options.geometry_source == GeometrySource::VISUAL ? 1 : 0);
  out.u32(request.options.strict_world ? 1 : 0);
  out.u32(request.options.read_includes_in_world ? 1 : 0);
  out.string(request.scene_name);
  out.u32(request.cache.enabled ? 1 : 0);
  out.string(request.cache.directory);
  out.u64(std::uint64_t(request.cache.max_mb));
  out.string(request.cache_identity);
  return bytes;
}

LoadRequest decodeRequest(const std::string& bytes)
{
  const std::string source = "the load request";
  if (bytes.size() < sizeof(REQUEST_MAGIC) || bytes.compare(0, sizeof(REQUEST_MAGIC), REQUEST_MAGIC, 4) != 0)
    throw MapBuilderError(source + ": no request");
  ByteReader in(bytes.data() + sizeof(REQUEST_MAGIC), bytes.size() - sizeof(REQUEST_MAGIC), source);
  if (in.u32("version") != REQUEST_VERSION)
    in.fail("another version of map_builder wrote it");
  LoadRequest request;
  request.entries.resize(in.count("entries", 8 + 7 * 8));
  for (SceneEntry& entry : request.entries)
  {
    entry.file = in.string("file");
    for (double& value : entry.placement.pose)
      value = in.f64("pose");
    entry.placement.scale = in.f64("scale");
  }
  request.options.exclude_models = in.strings("exclude_models");
  request.options.geometry_source = in.u32("geometry_source") == 1 ? GeometrySource::VISUAL : GeometrySource::COLLISION;
  request.options.strict_world = in.u32("strict_world") != 0;
  request.options.read_includes_in_world = in.u32("read_includes_in_world") != 0;
  request.scene_name = in.string("scene_name");
  request.cache.enabled = in.u32("load_cache") != 0;
  request.cache.directory = in.string("load_cache_dir");
  request.cache.max_mb = std::int64_t(in.u64("load_cache_max_mb"));
  request.cache_identity = in.string("cache identity");
  if (in.left() != 0)
    in.fail("bytes left over");
  return request;
}

// ------------------------------------------------------------------------------------ the reply

void appendRecord(std::string& out, char tag, const std::string& payload)
{
  out.push_back(tag);
  ByteWriter(out).u64(payload.size());
  out += payload;
}

/// What the worker wrote before it ended, however it ended.
struct Reply
{
  std::string last_file;  ///< the last `R`
  bool out_of_memory = false;
  std::uint64_t peak_kib = 0;  ///< `P`
  bool has_model = false;
  LoadedModel model;
  bool has_error = false;
  ErrorKind error_kind = ErrorKind::OTHER;
  std::string error;
};

/// Reads the records of `bytes`; a record cut short (a worker killed while it wrote) ends the reading.
Reply readReply(const std::string& bytes, const std::string& source)
{
  Reply reply;
  std::size_t at = 0;
  while (bytes.size() - at >= 9)
  {
    const char tag = bytes[at];
    ByteReader header(bytes.data() + at + 1, 8, source);
    const std::uint64_t size = header.u64("record length");
    if (size > bytes.size() - at - 9)
      break;
    const char* payload = bytes.data() + at + 9;
    at += 9 + std::size_t(size);
    if (tag == 'R')
      reply.last_file.assign(payload, std::size_t(size));
    else if (tag == 'O')
      reply.out_of_memory = true;
    else if (tag == 'P')
      reply.peak_kib = ByteReader(payload, std::size_t(size), source).u64("peak memory");
    else if (tag == 'M')
    {
      reply.model = decodeLoadedModel(payload, std::size_t(size), source);
      reply.has_model = true;
    }
    else if (tag == 'E')
    {
      ByteReader in(payload, std::size_t(size), source);
      reply.error_kind = ErrorKind(in.u32("error kind"));
      reply.error = in.string("error message");
      reply.has_error = true;
    }
    else
      throw MapBuilderError(source + ": a record of unknown kind " +
                            std::to_string(int(static_cast<unsigned char>(tag))));
  }
  return reply;
}

// ------------------------------------------------------------------------------------ the worker

/// The worker's reply stream; written under a lock (loaders read files on several threads).
int reply_fd = -1;
std::mutex reply_mutex;

void writeAll(const std::string& bytes)
{
  std::size_t written = 0;
  while (written < bytes.size())
  {
    const ssize_t n = ::write(reply_fd, bytes.data() + written, bytes.size() - written);
    if (n < 0 && errno == EINTR)
      continue;
    if (n <= 0)
      std::_Exit(3);  // the parent has gone
    written += std::size_t(n);
  }
}

void sendRecord(char tag, const std::string& payload)
{
  std::string record;
  appendRecord(record, tag, payload);
  const std::lock_guard<std::mutex> lock(reply_mutex);
  writeAll(record);
}

void reportFileOpened(const std::string& path)
{
  sendRecord('R', path);
}

/// operator new ran out: say so before the failure unwinds (or crashes a library that does not
/// expect it), with a record made beforehand, since there is no memory to make one now.
char out_of_memory_record[9] = { 'O', 0, 0, 0, 0, 0, 0, 0, 0 };
std::atomic<bool> out_of_memory_sent{ false };
void onOutOfMemory()
{
  if (!out_of_memory_sent.exchange(true))
  {
    const std::lock_guard<std::mutex> lock(reply_mutex);
    ssize_t ignored = ::write(reply_fd, out_of_memory_record, sizeof(out_of_memory_record));
    (void)ignored;
  }
  std::set_new_handler(nullptr);  // the next failure throws std::bad_alloc at once
  throw std::bad_alloc();
}

/**
 * This process's peak resident memory [KiB]: VmHWM, which counts this program only. (getrusage's
 * ru_maxrss would also count the parent's memory, which posix_spawn's child shares until it execs.)
 */
std::uint64_t peakResidentKib()
{
  std::FILE* status = std::fopen("/proc/self/status", "r");
  std::uint64_t kib = 0;
  char line[256];
  while (status != nullptr && std::fgets(line, sizeof(line), status) != nullptr)
    if (std::strncmp(line, "VmHWM:", 6) == 0)
      kib = std::strtoull(line + 6, nullptr, 10);
  if (status != nullptr)
    std::fclose(status);
  return kib;
}

void sendError(ErrorKind kind, const std::string& message)
{
  std::string payload;
  ByteWriter out(payload);
  out.u32(std::uint32_t(kind));
  out.string(message);
  sendRecord('E', payload);
}

void setLimit(int resource, rlim_t soft, rlim_t hard)
{
  const rlimit limit = { soft, hard };
  if (::setrlimit(resource, &limit) != 0)
    throw MapBuilderError(std::string("cannot set the worker's limits: ") + std::strerror(errno));
}

std::string readStandardInput()
{
  std::string bytes;
  char buffer[65536];
  for (;;)
  {
    const ssize_t n = ::read(STDIN_FILENO, buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR)
      continue;
    if (n <= 0)
      break;
    bytes.append(buffer, std::size_t(n));
    if (bytes.size() > MAX_REQUEST_BYTES)
      throw MapBuilderError("the load request is larger than " + std::to_string(MAX_REQUEST_BYTES) + " bytes");
  }
  return bytes;
}

// ------------------------------------------------------------------------------------ the parent

std::string describeScene(const std::vector<SceneEntry>& entries)
{
  std::string files;
  for (std::size_t e = 0; e < entries.size(); ++e)
    files += (e ? "\" + \"" : "") + entries[e].file;
  return (entries.size() == 1 ? "model \"" : "scene \"") + files + "\"";
}

std::string mebibytes(std::int64_t mb)
{
  return std::to_string(mb) + " MiB";
}

/// The worker program beside a file (a library or a program) in `dir`.
void addCandidates(std::vector<std::string>& candidates, const std::filesystem::path& dir)
{
  candidates.push_back((dir / WORKER_PROGRAM).string());
  candidates.push_back((dir / "map_builder" / WORKER_PROGRAM).string());
  candidates.push_back((dir / ".." / "bin" / WORKER_PROGRAM).lexically_normal().string());
  candidates.push_back((dir / ".." / "lib" / "map_builder" / WORKER_PROGRAM).lexically_normal().string());
}

bool isExecutable(const std::string& path)
{
  std::error_code error;
  return std::filesystem::is_regular_file(path, error) && ::access(path.c_str(), X_OK) == 0;
}
}  // namespace

LoadWorkerSettings LoadWorkerSettings::off()
{
  LoadWorkerSettings settings;
  settings.enabled = false;
  return settings;
}

void LoadWorkerSettings::validate() const
{
  if (memory_limit_mb < 256 || memory_limit_mb > MAX_LOAD_LIMIT_MB)
    throw ParameterError("invalid parameter load_memory_limit_mb = " + std::to_string(memory_limit_mb) +
                         ": must be 256 to " + std::to_string(MAX_LOAD_LIMIT_MB) +
                         " (the worker's libraries alone take about 150 MiB of address space)");
  if (!(time_limit_s >= 1.0 && time_limit_s <= MAX_LOAD_TIME_LIMIT))
    throw ParameterError("invalid parameter load_time_limit = " + formatSignificant(time_limit_s, 6) +
                         ": must be 1 to " + formatSignificant(MAX_LOAD_TIME_LIMIT, 6) + " seconds");
  if (output_limit_mb < 1 || output_limit_mb > MAX_LOAD_LIMIT_MB)
    throw ParameterError("invalid parameter load_output_limit_mb = " + std::to_string(output_limit_mb) +
                         ": must be 1 to " + std::to_string(MAX_LOAD_LIMIT_MB));
}

std::string findLoadWorker(std::string& searched)
{
  std::vector<std::string> candidates;
  if (const char* set = std::getenv("MAP_BUILDER_LOAD_WORKER"); set != nullptr && *set != '\0')
  {
    searched = std::string("MAP_BUILDER_LOAD_WORKER = ") + set;
    return isExecutable(set) ? std::string(set) : std::string();
  }
  Dl_info info{};
  if (::dladdr(reinterpret_cast<const void*>(&findLoadWorker), &info) != 0 && info.dli_fname != nullptr)
  {
    std::error_code error;
    const std::filesystem::path library = std::filesystem::canonical(info.dli_fname, error);
    if (!error)
      addCandidates(candidates, library.parent_path());
  }
  std::error_code error;
  const std::filesystem::path program = std::filesystem::canonical("/proc/self/exe", error);
  if (!error)
    addCandidates(candidates, program.parent_path());
#ifdef MAP_BUILDER_LOAD_WORKER_INSTALLED
  candidates.push_back(MAP_BUILDER_LOAD_WORKER_INSTALLED);
#endif
#ifdef MAP_BUILDER_LOAD_WORKER_BUILT
  candidates.push_back(MAP_BUILDER_LOAD_WORKER_BUILT);
#endif
  searched.clear();
  for (const std::string& candidate : candidates)
  {
    if (isExecutable(candidate))
      return candidate;
    if (searched.find(candidate) == std::string::npos)
      searched += (searched.empty() ? "" : ", ") + candidate;
  }
  return "";
}

LoadedModel loadSceneInWorker(const std::vector<SceneEntry>& entries, const ModelLoadOptions& options,
                              const std::string& scene_name, const LoadCacheSettings& cache,
                              const LoadWorkerSettings& worker)
{
  worker.validate();
  cache.validate();
  if (!worker.enabled || options.keep_parsed_model_files)
    return loadScene(entries, options, scene_name, cache);
  // A hit reads only the cache's own entry and the files it lists, with no parser: a scene whose
  // every entry hits needs no worker (and is as fast as a hit in this process).
  if (cache.enabled && !entries.empty())
  {
    std::vector<LoadedModel> hits;
    for (const SceneEntry& entry : entries)
    {
      std::optional<LoadedModel> hit = loadFromCacheOnly(entry.file, entry.placement, options, cache);
      if (!hit)
        break;
      hits.push_back(*std::move(hit));
    }
    if (hits.size() == entries.size())
    {
      std::size_t next = 0;
      return detail::assembleScene(entries, scene_name, [&](const SceneEntry&) { return std::move(hits[next++]); });
    }
  }
  const std::string what = describeScene(entries);
  std::string searched;
  const std::string program = findLoadWorker(searched);
  if (program.empty())
    throw ModelLoadError("Cannot load " + what + ": the program " + WORKER_PROGRAM + " that loads models is not in " +
                         searched + " (set MAP_BUILDER_LOAD_WORKER to its path, or load_in_worker to false)");

  const auto start = std::chrono::steady_clock::now();
  const unsigned threads = std::max(1u, std::thread::hardware_concurrency());
  const double cpu_limit_s = std::ceil(worker.time_limit_s * threads);
  SubprocessOptions run;
  run.stdin_mode = ChildStream::PIPE;
  run.input = encodeRequest({ entries, options, scene_name, cache, detail::loadCacheIdentity() });
  run.stderr_mode = ChildStream::INHERIT;  // the libraries' own messages go where they would in this process
  run.timeout_s = worker.time_limit_s;
  run.output_limit = std::size_t(worker.output_limit_mb) << 20;
  run.own_process_group = true;  // xacro and whatever else it starts end with it
  SubprocessResult result;
  try
  {
    result = runSubprocess(program,
                           { program, "--memory-limit-mb", std::to_string(worker.memory_limit_mb), "--cpu-limit-s",
                             formatSignificant(cpu_limit_s, 6), "--parent", std::to_string(::getpid()) },
                           run);
  }
  catch (const SubprocessError& error)
  {
    throw ModelLoadError("Cannot load " + what + ": " + error.what());
  }
  const double seconds = secondsSince(start);

  Reply reply;
  std::string unreadable;
  try
  {
    reply = readReply(result.out, "the reply of " + program);
  }
  catch (const MapBuilderError& error)
  {
    unreadable = error.what();
  }
  const std::string where = reply.last_file.empty() ? "" : " (the last file it opened: \"" + reply.last_file + "\")";
  const std::string memory_hint =
      " the load needed more than load_memory_limit_mb = " + mebibytes(worker.memory_limit_mb) +
      " of address space; raise load_memory_limit_mb if the model really needs it";

  if (result.succeeded() && reply.has_model)
  {
    LoadedModel model = std::move(reply.model);
    model.stages.push_back({ "worker", seconds,
                             "a process of its own: peak " + formatFixed(double(reply.peak_kib) / 1024.0, 0) +
                                 " MiB, " + formatFixed(double(result.out.size()) / double(1 << 20), 1) +
                                 " MiB handed back" });
    return model;
  }
  if (result.succeeded() && reply.has_error)
  {
    if (reply.out_of_memory)
      throw ModelLoadError(
          (reply.error_kind == ErrorKind::MODEL_LOAD ? reply.error : "Cannot load " + what + ": " + reply.error) +
          where + ";" + memory_hint);
    if (reply.error_kind == ErrorKind::PARAMETER)
      throw ParameterError(reply.error);
    if (reply.error_kind == ErrorKind::MODEL_LOAD)
      throw ModelLoadError(reply.error);
    throw ModelLoadError("Cannot load " + what + ": " + reply.error);
  }

  // It did not finish by itself.
  std::string reason;
  if (result.timed_out)
    reason = "it took longer than load_time_limit = " + formatSignificant(worker.time_limit_s, 6) +
             " s and was stopped" + where + "; raise load_time_limit if the model really takes that long";
  else if (result.output_limit_exceeded)
    reason = "the loaded model is larger than load_output_limit_mb = " + mebibytes(worker.output_limit_mb) +
             " and was refused" + where + "; raise load_output_limit_mb if the model really is that large";
  else if (reply.out_of_memory)
    reason = "it ran out of memory (" + result.describeEnd() + ")" + where + ";" + memory_hint;
  else if (!result.exited() && WTERMSIG(result.wait_status) == SIGXCPU)
    reason = "it used more than its " + formatSignificant(cpu_limit_s, 6) +
             " s of CPU time (load_time_limit = " + formatSignificant(worker.time_limit_s, 6) + " s on " +
             std::to_string(threads) + " cores) and was stopped" + where +
             "; raise load_time_limit if the model really takes that long";
  else if (!result.exited())
    reason = "the parser crashed (" + result.describeEnd() + ")" + where +
             "; the file is malformed or a parser has a fault: map_builder itself is unharmed";
  else if (!unreadable.empty())
    reason = "the worker's reply is unreadable (" + unreadable + ")";
  else
    reason = "the worker ended with " + result.describeEnd() + " without an answer" + where;
  throw ModelLoadError("Cannot load " + what + ": " + reason);
}

int runLoadWorker(int argc, char** argv)
{
  // The reply needs a stream of its own: whatever the libraries print to standard output goes to
  // standard error instead.
  reply_fd = ::fcntl(STDOUT_FILENO, F_DUPFD_CLOEXEC, 3);
  if (reply_fd < 0 || ::dup2(STDERR_FILENO, STDOUT_FILENO) < 0)
    return 2;
  try
  {
    std::int64_t memory_limit_mb = 0;
    double cpu_limit_s = 0.0;
    long parent = 0;
    for (int a = 1; a + 1 < argc; a += 2)
    {
      const std::string flag = argv[a];
      if (flag == "--memory-limit-mb")
        memory_limit_mb = std::stoll(argv[a + 1]);
      else if (flag == "--cpu-limit-s")
        cpu_limit_s = std::stod(argv[a + 1]);
      else if (flag == "--parent")
        parent = std::stol(argv[a + 1]);
      else
        throw MapBuilderError("unknown argument " + flag);
    }
    if (memory_limit_mb <= 0 || cpu_limit_s <= 0.0)
      throw MapBuilderError(std::string(WORKER_PROGRAM) +
                            " is started by map_builder: --memory-limit-mb N --cpu-limit-s S [--parent PID], "
                            "the request on standard input");
    // It dies with the process that started it, even one that is killed.
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (parent != 0 && ::getppid() != pid_t(parent))
      return 3;
    setLimit(RLIMIT_CORE, 0, 0);  // a crash on a hostile file leaves no core file behind
#ifndef __SANITIZE_ADDRESS__
    const rlim_t address_space = rlim_t(memory_limit_mb) << 20;
    setLimit(RLIMIT_AS, address_space, address_space);
#else
    // AddressSanitizer reserves terabytes of address space for its shadow memory: a sanitizer build
    // bounds the worker's time and output only.
#endif
    const rlim_t cpu = rlim_t(std::ceil(cpu_limit_s));
    setLimit(RLIMIT_CPU, cpu, cpu + 5);
    // Each malloc arena reserves 64 MiB of address space: one per thread would take a many-core
    // machine's limit before anything is loaded.
    mallopt(M_ARENA_MAX, 2);
    std::set_new_handler(onOutOfMemory);

    const LoadRequest request = decodeRequest(readStandardInput());
    detail::setLoadCacheIdentity(request.cache_identity);
    detail::setFileReadObserver(reportFileOpened);
    try
    {
      const LoadedModel model = loadScene(request.entries, request.options, request.scene_name, request.cache);
      detail::setFileReadObserver(nullptr);
      std::string model_bytes = encodeLoadedModel(model);
      std::string peak;
      ByteWriter(peak).u64(peakResidentKib());
      sendRecord('P', peak);
      sendRecord('M', model_bytes);
    }
    catch (const ParameterError& error)
    {
      sendError(ErrorKind::PARAMETER, error.what());
    }
    catch (const ModelLoadError& error)
    {
      sendError(ErrorKind::MODEL_LOAD, error.what());
    }
    catch (const std::bad_alloc&)
    {
      sendError(ErrorKind::OTHER, "it ran out of memory");
    }
    catch (const std::exception& error)
    {
      sendError(ErrorKind::OTHER, error.what());
    }
    catch (...)
    {
      sendError(ErrorKind::OTHER, "a parser threw something that is not an exception");
    }
  }
  catch (const std::exception& error)
  {
    sendError(ErrorKind::OTHER, std::string(WORKER_PROGRAM) + ": " + error.what());
  }
  // The model is handed back: no library's static destructors may still fail or hang the exit.
  std::_Exit(0);
}

}  // namespace map_builder::core
