#pragma once

#include <functional>

namespace map_builder::core
{
/// The `threads` option resolved: a positive count as it is; 0 (or less) means
/// std::thread::hardware_concurrency(), at least 1.
int resolveThreads(int threads);

/**
 * Runs body(item) for every item in [0, count) on up to `threads` threads (resolveThreads(); never more threads than
 * items), the calling thread being one of them. Items are handed out dynamically, so `body` must make each item's
 * writes disjoint from the others'. `progress`, if set, is called from the calling thread only, with the fraction of
 * items finished. After the first exception thrown by a body no new item starts; it is rethrown here once every
 * thread has stopped. A count of 0 or less runs nothing.
 */
void parallelFor(int count, int threads, const std::function<void(int)>& body,
                 const std::function<void(double)>& progress = nullptr);

}  // namespace map_builder::core
