// A fixed pool of worker threads that runs batches of independent jobs.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace hyperfit {

/// Runs `job(i)` for i in [0, count) on `threads` workers (the caller is one of them) and
/// waits. A job that throws does not stop the others: once every job has run, Run rethrows the
/// first exception thrown (a lost module controller, say). Workers persist between batches.
///
/// A solve issues batches of a few jobs of tens to hundreds of microseconds each (a beam layer's
/// bases, the module controllers), as fast as a condition variable wakes a thread, so workers
/// and the waiting caller first spin for up to `spin` (checking an atomic) and only then block:
/// a batch that arrives within it starts at once. Each job index is claimed with a
/// compare-and-swap on one word holding (batch, job count, next index), so a late worker can
/// never run an index of another batch than the one it saw.
class ThreadPool {
 public:
  explicit ThreadPool(int threads, std::chrono::microseconds spin = std::chrono::microseconds(100));
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  void Run(int count, const std::function<void(int worker, int job)>& job);

 private:
  void Work(int worker);
  // one batch of at most kMaxBatch jobs, `first` .. `first` + count - 1
  void RunBatch(int first, int count, const std::function<void(int, int)>& job);
  // claims the next index of batch `batch` (and says its job count); false once it is
  // exhausted or another batch began
  bool Claim(std::uint32_t batch, int* index, int* count);
  void Finish(int count);
  static constexpr int kMaxBatch = 0xffff;

  std::vector<std::thread> workers_;
  const std::chrono::microseconds spin_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  // (batch << 32) | (job count << 16) | next index; job_ and first_ are written before a
  // batch is published and read only by a thread holding one of its unfinished indices
  std::atomic<std::uint64_t> ticket_{0};
  std::atomic<int> finished_{0};
  std::atomic<int> first_{0};
  std::atomic<const std::function<void(int, int)>*> job_{nullptr};
  std::atomic<bool> stop_{false};
};

}  // namespace hyperfit
