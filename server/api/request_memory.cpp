#include "api/request_memory.hpp"

#include <malloc.h>

namespace appell::api {

void retainFreedMemory() {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // glibc's largest (DEFAULT_MMAP_THRESHOLD_MAX on 64-bit)
  mallopt(M_TRIM_THRESHOLD, 128 << 20);
}

}  // namespace appell::api
