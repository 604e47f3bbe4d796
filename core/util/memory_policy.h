#pragma once
// How the process's allocator treats large freed blocks.
//
// A measurement allocates and frees a few hundred MB of frame-sized buffers (12 MB per float
// plane of a 2048 x 1500 frame). With glibc's defaults such blocks come from fresh mmap()s or
// from arena memory trimmed back to the kernel, so every page of every buffer is faulted in
// and zeroed again on each frame. On the development VM that made page faults the largest
// single cost (decode 48 -> 80 ms in rivetd; a decode-and-measure loop 65 -> 300 ms when the
// host was reclaiming memory). KeepFreedMemoryForReuse keeps freed memory in the process, at
// the price of a steady resident set (load_bench reports it); the arena cap bounds it to a
// few frames' worth per core. Call it once, first thing in main().
namespace rivet::core {

void KeepFreedMemoryForReuse();

}  // namespace rivet::core
