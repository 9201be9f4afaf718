// Deterministic parallel loops on one thread runtime, OpenMP (which libsharp
// uses too, so --threads governs both). Work is cut into fixed items
// independent of the thread count, so results are bit-identical at any
// --threads. A parallel_for reached from inside another runs serially on its
// caller's thread: nesting never multiplies threads.
#pragma once
#include <functional>

namespace fogmap {

// Threads for parallel_for and the SH transforms; 0 = all cores (or
// $OMP_NUM_THREADS). Set once from the CLI, before any parallel work.
void set_thread_count(int threads);
int thread_count();

// Calls body(i) for i in [0, count), items spread over the threads. Each
// item must write only its own outputs. The first exception is rethrown
// (the items not yet started are skipped).
void parallel_for(int count, const std::function<void(int)>& body);

}  // namespace fogmap
