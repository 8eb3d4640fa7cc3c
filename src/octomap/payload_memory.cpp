// The memory the serialised streams are written into: the payload's streams, allocated once at their
// exact size and left uninitialised, and the tiled build's per-tile bytes, mapped so that freeing
// each one gives its pages back at once. Large buffers ask for transparent huge pages (the Linux
// kernel's Documentation/admin-guide/mm/transhuge.rst, MADV_HUGEPAGE).

#include "octomap/internal/payload_memory.h"

#include <sys/mman.h>

#include <cstddef>
#include <cstdint>
#include <new>

namespace map_builder::core
{
namespace detail
{
namespace
{
/// Asks for transparent huge pages for a large buffer about to be written whole: a fault per 2 MiB
/// instead of per 4 KiB saves a third of the time the writing takes.
void adviseHugePages(void* data, std::size_t bytes)
{
#if defined(MADV_HUGEPAGE)
  constexpr std::size_t HUGE_PAGE = std::size_t(2) << 20;
  if (bytes >= 4 * HUGE_PAGE)
  {
    const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(data) + HUGE_PAGE - 1) & ~(HUGE_PAGE - 1);
    const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(HUGE_PAGE - 1);
    if (end > begin)
      madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);  // advice only: failure changes nothing
  }
#else
  (void)data;
  (void)bytes;
#endif
}
}  // namespace

void allocateStream(PayloadBytes& stream, std::size_t bytes, std::size_t headroom)
{
  stream = PayloadBytes(bytes, headroom, UNINITIALIZED);
  adviseHugePages(stream.data(), bytes);
}

ReleasedBytes::ReleasedBytes(std::size_t size) : size_(size)
{
  // Below this the heap serves better: a mapping costs a system call and whole pages.
  constexpr std::size_t MAPPED_MIN_BYTES = std::size_t(256) << 10;
  if (size < MAPPED_MIN_BYTES)
  {
    data_ = size ? new std::int8_t[size] : nullptr;
    return;
  }
  void* pages = mmap(nullptr, size, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (pages == MAP_FAILED)
    throw std::bad_alloc();
  data_ = static_cast<std::int8_t*>(pages);
  mapped_ = true;
  adviseHugePages(data_, size);
}

void ReleasedBytes::reset()
{
  if (mapped_)
    munmap(data_, size_);
  else
    delete[] data_;
  data_ = nullptr;
  size_ = 0;
  mapped_ = false;
}

}  // namespace detail
}  // namespace map_builder::core
