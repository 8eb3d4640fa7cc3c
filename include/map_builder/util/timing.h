#pragma once

#include <chrono>

namespace map_builder::core
{
/// Seconds elapsed on the steady clock since `start` (never negative, unaffected by changes of the wall clock).
inline double secondsSince(std::chrono::steady_clock::time_point start)
{
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace map_builder::core
