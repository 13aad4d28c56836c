// trajectory.csv written on a thread of its own.
//
// Formatting the trajectory (23 numbers per robot and sample) costs about as
// much as simulating it, so the recorder hands rows over in batches to a
// writer thread and the step loop goes on. The bytes are those of
// CsvFile::WriteRow in the same order: the file does not depend on the
// thread. Batches are allocated once, so the step loop does not allocate;
// when the writer falls behind, the producer waits (bounded memory).
#pragma once

#include <array>
#include <condition_variable>
#include <exception>
#include <filesystem>
#include <mutex>
#include <thread>
#include <vector>

#include "formation_io/run_directory.hpp"

namespace formation::io {

class TrajectoryWriter {
 public:
  /// Rows per batch handed to the writer thread.
  static constexpr size_t kBatchRows = 1024;
  /// Batches in flight (filled by the producer, written by the thread).
  static constexpr int kBatches = 4;

  /// Creates the file (header line) and starts the writer thread.
  TrajectoryWriter(const std::filesystem::path& path, const std::string& header);
  /// Writes what was queued and stops the thread (the file is not fsync'ed).
  ~TrajectoryWriter();
  TrajectoryWriter(const TrajectoryWriter&) = delete;
  TrajectoryWriter& operator=(const TrajectoryWriter&) = delete;

  /// Queues one row. Throws the writer thread's I/O error, if it had one.
  void Write(const TrajectoryRow& row);
  /// Returns once every queued row has been formatted and handed to the
  /// file (timing a run includes its output). Throws like Write.
  void Drain();
  /// Writes everything queued, joins the thread, flushes and closes the
  /// file; throws on any I/O error.
  void Close();

 private:
  void Submit();        // hands the current batch to the thread
  void Run();           // the writer thread
  void RethrowError();  // producer side: the thread's error, if any

  CsvFile file_;
  std::array<std::vector<TrajectoryRow>, kBatches> batches_;
  int filling_ = -1;  ///< batch the producer fills (-1: none yet)

  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<int> free_, full_;  ///< batch indices, capacity kBatches (FIFO for full_)
  bool stop_ = false;
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace formation::io
