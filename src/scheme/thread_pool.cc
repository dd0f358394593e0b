#include "hyperfit/scheme/thread_pool.h"

#include <algorithm>
#include <chrono>
#include <exception>

namespace hyperfit {
namespace {

std::uint32_t Batch(std::uint64_t t) { return static_cast<std::uint32_t>(t >> 32); }
int Count(std::uint64_t t) { return static_cast<int>((t >> 16) & 0xffffu); }
int Index(std::uint64_t t) { return static_cast<int>(t & 0xffffu); }

// spins until `ready()` or `spin` has passed; true if ready
template <class F>
bool SpinFor(std::chrono::microseconds spin, F ready) {
  if (spin.count() <= 0) return ready();
  const auto until = std::chrono::steady_clock::now() + spin;
  for (int k = 0;; ++k) {
    if (ready()) return true;
    if ((k & 63) == 63) {
      if (std::chrono::steady_clock::now() >= until) return ready();
      std::this_thread::yield();
    }
  }
}

}  // namespace

ThreadPool::ThreadPool(int threads, std::chrono::microseconds spin) : spin_(spin) {
  for (int w = 1; w < threads; ++w) workers_.emplace_back([this, w] { Work(w); });
}

ThreadPool::~ThreadPool() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  for (auto& t : workers_) t.join();
}

bool ThreadPool::Claim(std::uint32_t batch, int* index, int* count) {
  std::uint64_t t = ticket_.load(std::memory_order_acquire);
  while (Batch(t) == batch && Index(t) < Count(t)) {
    if (ticket_.compare_exchange_weak(t, t + 1, std::memory_order_acq_rel, std::memory_order_acquire)) {
      *index = Index(t);
      *count = Count(t);
      return true;
    }
  }
  return false;
}

void ThreadPool::Finish(int count) {
  if (finished_.fetch_add(1, std::memory_order_acq_rel) + 1 == count) {
    std::lock_guard<std::mutex> lock(mutex_);  // the caller may be about to block
    done_.notify_all();
  }
}

void ThreadPool::Run(int count, const std::function<void(int, int)>& job) {
  // an exception must not leave a worker (std::terminate) nor the caller while workers still
  // run the job: each is caught, and the first rethrown after the batch
  std::exception_ptr thrown;
  std::mutex thrown_mutex;
  const std::function<void(int, int)> guarded = [&](int worker, int i) {
    try {
      job(worker, i);
    } catch (...) {
      const std::lock_guard<std::mutex> lock(thrown_mutex);
      if (!thrown) thrown = std::current_exception();
    }
  };
  if (workers_.empty() || count <= 1) {
    for (int i = 0; i < count; ++i) guarded(0, i);
  } else {
    for (int first = 0; first < count; first += kMaxBatch) RunBatch(first, std::min(kMaxBatch, count - first), guarded);
  }
  if (thrown) std::rethrow_exception(thrown);
}

void ThreadPool::RunBatch(int first, int count, const std::function<void(int, int)>& job) {
  std::uint32_t batch;
  {
    // publish: the job first, then the batch with its count (no worker can claim before)
    std::lock_guard<std::mutex> lock(mutex_);
    batch = Batch(ticket_.load(std::memory_order_relaxed)) + 1;
    finished_.store(0, std::memory_order_relaxed);
    job_.store(&job, std::memory_order_relaxed);
    first_.store(first, std::memory_order_relaxed);
    ticket_.store((static_cast<std::uint64_t>(batch) << 32) | (static_cast<std::uint64_t>(count) << 16),
                  std::memory_order_release);
  }
  wake_.notify_all();
  // the caller works too
  int i, n;
  while (Claim(batch, &i, &n)) {
    job(0, first + i);
    Finish(n);
  }
  auto done = [&] { return finished_.load(std::memory_order_acquire) == count; };
  if (!SpinFor(spin_, done)) {
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, done);
  }
}

void ThreadPool::Work(int worker) {
  std::uint32_t seen = 0;
  auto arrived = [&] { return stop_.load(std::memory_order_acquire) || Batch(ticket_.load(std::memory_order_acquire)) != seen; };
  while (true) {
    if (!SpinFor(spin_, arrived)) {
      std::unique_lock<std::mutex> lock(mutex_);
      wake_.wait(lock, arrived);
    }
    if (stop_.load(std::memory_order_acquire)) return;
    seen = Batch(ticket_.load(std::memory_order_acquire));
    int i, n;
    while (Claim(seen, &i, &n)) {
      // the claimed index keeps its batch (and so job_ and first_) alive until Finish
      (*job_.load(std::memory_order_acquire))(worker, first_.load(std::memory_order_acquire) + i);
      Finish(n);
    }
  }
}

}  // namespace hyperfit
