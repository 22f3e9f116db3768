#include "api/request_memory.hpp"

#include <malloc.h>

#include <cstdlib>
#include <initializer_list>

namespace appell::api {

void retainFreedMemory() {
  for (const char* set : {"GLIBC_TUNABLES", "MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_"})
    if (std::getenv(set) != nullptr) return;
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's largest (DEFAULT_MMAP_THRESHOLD_MAX on 64-bit)
  mallopt(M_TRIM_THRESHOLD, 128 << 20);
}

// malloc_trim gives back the free top of the main heap only, and a thread's heap (64 MiB) never
// reaches the trim threshold to shrink itself: eight concurrent 100,000-sample requests left
// 430 MB resident with a heap per thread, 19 MB with one, and took the same 2.7–2.8 s (requests
// allocate little but their series).
void allocateFromOneHeap() {
  for (const char* set : {"GLIBC_TUNABLES", "MALLOC_ARENA_MAX"})
    if (std::getenv(set) != nullptr) return;
  mallopt(M_ARENA_MAX, 1);
}

}  // namespace appell::api
