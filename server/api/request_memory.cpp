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

}  // namespace appell::api
