#include "map_builder/util/parallel_for.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace map_builder::core
{
int resolveThreads(int threads)
{
  if (threads > 0)
    return threads;
  return std::max(1, int(std::thread::hardware_concurrency()));
}

void parallelFor(int count, int threads, const std::function<void(int)>& body,
                 const std::function<void(double)>& progress)
{
  threads = std::min(resolveThreads(threads), std::max(count, 1));
  std::atomic<int> next(0), done(0);
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto work = [&](bool report)
  {
    for (int item; (item = next++) < count;)
    {
      try
      {
        body(item);
      }
      catch (...)
      {
        std::lock_guard<std::mutex> lock(failure_mutex);
        if (!failure)
          failure = std::current_exception();
        next = count;
      }
      ++done;
      if (report && progress)
        progress(double(done) / double(count));
    }
  };
  std::vector<std::thread> workers;
  for (int t = 1; t < threads; ++t)
    workers.emplace_back(work, false);
  work(true);
  for (std::thread& worker : workers)
    worker.join();
  if (failure)
    std::rethrow_exception(failure);
}

}  // namespace map_builder::core
