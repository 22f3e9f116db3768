// How the process's allocator treats the large, short-lived blocks of requests.
#pragma once

namespace appell::api {

// An energy response of 10,001 samples builds tens of megabytes of series and text. glibc hands
// blocks that large back to the kernel when they are freed, so the next request faults every
// page in again, which costs more than computing it (3.6x on the seed's request on a VM). This
// makes blocks up to 32 MiB come from the heap and keeps up to 128 MiB of it freed. Settings
// made through GLIBC_TUNABLES or MALLOC_*_ variables win: then nothing changes. Called once at
// the start of a process that answers requests.
void retainFreedMemory();

// Every thread allocates from one heap, so that a server idle for 2 s can give all it freed
// back (malloc_trim), which it cannot from glibc's heaps of threads. Not where GLIBC_TUNABLES or
// MALLOC_ARENA_MAX is set. Called by the server before its threads start.
void allocateFromOneHeap();

}  // namespace appell::api
