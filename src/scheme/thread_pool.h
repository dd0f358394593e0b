// A fixed pool of worker threads that runs batches of independent jobs.
#pragma once

#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace hf {

/// Runs `job(i)` for i in [0, count) on `threads` workers (the caller is one of them) and
/// waits. Jobs must not throw (wrap them). Workers persist between batches.
class ThreadPool {
 public:
  explicit ThreadPool(int threads);
  ~ThreadPool();
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }
  void Run(int count, const std::function<void(int worker, int job)>& job);

 private:
  void Work(int worker);
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(int, int)>* job_ = nullptr;
  int count_ = 0, next_ = 0, finished_ = 0;
  long generation_ = 0;
  bool stop_ = false;
};

}  // namespace hf
