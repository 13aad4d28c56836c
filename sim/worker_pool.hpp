// A fixed set of threads that runs the core's parallel jobs (ParallelJobs):
// the caller's thread takes jobs too, so threads = 2 uses one extra thread.
#pragma once

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <thread>
#include <vector>

#include "formation/navigation.hpp"

namespace formation::sim {

class WorkerPool final : public ParallelJobs {
 public:
  /// threads >= 1 in all, the caller's included; 1 runs everything inline.
  explicit WorkerPool(int threads);
  ~WorkerPool() override;
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int Concurrency() const override { return static_cast<int>(workers_.size()) + 1; }
  void Run(int jobs, void (*body)(void* context, int job), void* context) override;

 private:
  void TakeJobs();
  void Work();

  std::mutex mutex_;
  std::condition_variable start_, done_;
  long long generation_ = 0;  ///< bumped by every Run
  int busy_ = 0;              ///< workers still in the current Run
  bool stop_ = false;
  int jobs_ = 0;
  void (*body_)(void*, int) = nullptr;
  void* context_ = nullptr;
  std::atomic<int> next_job_{0};
  std::vector<std::thread> workers_;
};

/// Threads to use for `requested` (0: one per core).
int ResolveThreads(int requested);

}  // namespace formation::sim
