// The execution layer: every verb that runs in parallel takes one `threads` value per call and
// runs on one persistent pool of worker threads shared by the whole library (started on first
// use, one worker per hardware thread less the caller, which works too).
//
//  - threads = 0: one per hardware thread (hardwareThreads()); n > 0: at most n at once.
//  - Work is split into the same contiguous chunks for a given count and thread count, and
//    every verb's result is independent of the thread count (each index writes its own output;
//    reductions combine per-chunk partial results in a fixed order).
//  - Calls may nest (a chunk may itself call parallelFor): the caller of a call runs that call's
//    chunks too, so nesting never waits on a worker that is not there.
//  - An exception thrown by a chunk stops that chunk; the one of the lowest failing chunk is
//    rethrown in the caller once every chunk has ended.
// OpenEXR decodes and encodes on its own global pool (ImfThreading.h) and OpenCV runs its own
// parallel loops; both are process-wide, so they cannot follow a call's count. By default
// OpenEXR's pool gets hardwareThreads() threads on the first EXR read or write and OpenCV keeps
// its own default; a program that runs one job at a time (the probe command) gives them its
// count with setProcessThreads.
#pragma once

namespace probe {

// std::thread::hardware_concurrency(), at least 1.
int hardwareThreads();

// The number of threads a call with `threads` runs on: 0 -> hardwareThreads(), else threads
// (negative counts are taken as 1).
int resolveThreads(int threads);

// The process-wide pools of the libraries probe calls (OpenCV's parallel loops, OpenEXR's codec
// pool) sized for `threads` threads in all (0: one per hardware thread; 1: none beside the
// caller, so a job with --threads 1 runs on one thread). OpenEXR's pool is started on the first
// EXR read or write, with this count (resized if it has started). Not for a program that runs
// calls with different counts side by side: the last count set wins for all of them.
void setProcessThreads(int threads);

}  // namespace probe
