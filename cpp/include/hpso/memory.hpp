#pragma once
// The process allocator's policy for the core's working buffers.

namespace hpso {

//! Lets the C library's allocator keep freed memory for reuse instead of handing it back
//! to the operating system after every plan. A fresh map, its context and its plan
//! allocate a few dozen buffers of a pixel per element (about 0.6 MB each on a 450 x 350 px
//! field); with glibc's defaults the larger ones are mapped and unmapped, or the heap is
//! trimmed, on every call, so each one-shot plan pays some thousand page faults and the
//! kernel's zeroing of every page again. Here buffers up to 32 MiB come from the heap and
//! up to 64 MiB of free heap stay with the process. Process wide and idempotent; no
//! result changes. Opt-in: a library must not change its host process's allocator on its
//! own, so the core never calls it; hpso_bench and the hpso command line do. Returns whether the allocator took the setting (false where the C
//! library is not glibc).
bool keep_freed_memory_for_reuse();

}  // namespace hpso
