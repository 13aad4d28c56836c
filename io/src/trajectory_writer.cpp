#include "formation_io/trajectory_writer.hpp"

#include <algorithm>

namespace formation::io {

TrajectoryWriter::TrajectoryWriter(const std::filesystem::path& path, const std::string& header)
    : file_(path, header) {
  free_.reserve(kBatches);
  full_.reserve(kBatches);
  for (int i = 0; i < kBatches; ++i) {
    batches_[static_cast<size_t>(i)].reserve(kBatchRows);
    free_.push_back(i);
  }
  thread_ = std::thread([this] { Run(); });
}

TrajectoryWriter::~TrajectoryWriter() {
  Submit();  // a run that fails keeps what it had recorded
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void TrajectoryWriter::Write(const TrajectoryRow& row) {
  if (filling_ < 0) {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [this] { return !free_.empty() || error_; });
    if (error_) {
      lock.unlock();
      RethrowError();
    }
    filling_ = free_.back();
    free_.pop_back();
  }
  std::vector<TrajectoryRow>& batch = batches_[static_cast<size_t>(filling_)];
  batch.push_back(row);
  if (batch.size() == kBatchRows) Submit();
}

void TrajectoryWriter::Submit() {
  if (filling_ < 0) return;
  {
    std::lock_guard lock(mutex_);
    full_.push_back(filling_);
  }
  filling_ = -1;
  changed_.notify_all();
}

void TrajectoryWriter::Drain() {
  Submit();
  {
    std::unique_lock lock(mutex_);
    changed_.wait(lock, [this] { return free_.size() == static_cast<size_t>(kBatches) || error_; });
  }
  RethrowError();
}

void TrajectoryWriter::Close() {
  Submit();
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  changed_.notify_all();
  if (thread_.joinable()) thread_.join();
  RethrowError();
  file_.Close();
}

void TrajectoryWriter::RethrowError() {
  std::exception_ptr error;
  {
    std::lock_guard lock(mutex_);
    error = error_;
  }
  if (error) std::rethrow_exception(error);
}

void TrajectoryWriter::Run() {
  std::unique_lock lock(mutex_);
  for (;;) {
    // Stop only once every submitted batch is written.
    changed_.wait(lock, [this] { return !full_.empty() || stop_; });
    if (full_.empty()) return;
    const int index = full_.front();
    full_.erase(full_.begin());  // at most kBatches entries: no allocation
    lock.unlock();
    std::vector<TrajectoryRow>& batch = batches_[static_cast<size_t>(index)];
    std::exception_ptr error;
    try {
      for (const TrajectoryRow& row : batch) file_.WriteRow(row);
    } catch (...) {
      error = std::current_exception();
    }
    batch.clear();
    lock.lock();
    if (error && !error_) error_ = error;
    free_.push_back(index);
    changed_.notify_all();
  }
}

}  // namespace formation::io
