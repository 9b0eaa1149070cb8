#include "hpso/memory.hpp"

#include <cstdlib>  // defines __GLIBC__ on glibc

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace hpso {

bool keep_freed_memory_for_reuse() {
#if defined(__GLIBC__)
    constexpr int kHeapUpTo = 32 << 20;   // glibc's largest mmap threshold on 64-bit
    constexpr int kKeepFree = 64 << 20;
    const bool mapped = mallopt(M_MMAP_THRESHOLD, kHeapUpTo) == 1;
    const bool trimmed = mallopt(M_TRIM_THRESHOLD, kKeepFree) == 1;
    return mapped && trimmed;
#else
    return false;
#endif
}

}  // namespace hpso
