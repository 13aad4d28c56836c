#include "worker_pool.hpp"

#include <algorithm>

namespace formation::sim {

WorkerPool::WorkerPool(int threads) {
  for (int i = 1; i < threads; ++i) workers_.emplace_back([this] { Work(); });
}

WorkerPool::~WorkerPool() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  start_.notify_all();
  for (std::thread& t : workers_) t.join();
}

void WorkerPool::TakeJobs() {
  for (int job = next_job_.fetch_add(1); job < jobs_; job = next_job_.fetch_add(1)) {
    body_(context_, job);
  }
}

void WorkerPool::Run(int jobs, void (*body)(void* context, int job), void* context) {
  {
    std::lock_guard lock(mutex_);
    jobs_ = jobs;
    body_ = body;
    context_ = context;
    next_job_.store(0);
    busy_ = static_cast<int>(workers_.size());
    ++generation_;
  }
  start_.notify_all();
  TakeJobs();
  std::unique_lock lock(mutex_);
  done_.wait(lock, [this] { return busy_ == 0; });
}

void WorkerPool::Work() {
  long long seen = 0;
  std::unique_lock lock(mutex_);
  for (;;) {
    start_.wait(lock, [&] { return stop_ || generation_ != seen; });
    if (stop_) return;
    seen = generation_;
    lock.unlock();
    TakeJobs();
    lock.lock();
    if (--busy_ == 0) done_.notify_one();
  }
}

int ResolveThreads(int requested) {
  if (requested > 0) return requested;
  return std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
}

}  // namespace formation::sim
