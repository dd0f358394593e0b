#include "hyperfit/control/planner.h"

#include <chrono>

namespace hyperfit {

Planner::Planner(Chain chain, SchemeParams params, PlanSolve solve)
    : scheme_(std::move(chain), params), solve_(std::move(solve)) {
  if (!solve_)
    solve_ = [](Scheme& s, const Backbone& curve, const Pose& X_WB, const std::vector<double>* previous) {
      return s.Solve(curve, X_WB, previous);
    };
  thread_ = std::thread([this] { Serve(); });
}

Planner::~Planner() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

bool Planner::Ask(long tick, Backbone curve, const Pose& X_WB, std::vector<double> previous) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (open_) return false;
    open_ = asked_ = true;
    done_ = false;
    tick_ = tick;
    curve_ = std::move(curve);
    base_ = X_WB;
    previous_ = std::move(previous);
  }
  cv_.notify_all();
  return true;
}

bool Planner::busy() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return open_;
}

std::optional<Plan> Planner::TryTake() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!done_) return std::nullopt;
  return TakeLocked();
}

std::optional<Plan> Planner::Take() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (!open_) return std::nullopt;
  cv_.wait(lock, [this] { return done_; });
  return TakeLocked();
}

std::optional<Plan> Planner::TakeLocked() {
  open_ = done_ = false;
  if (error_) {
    std::exception_ptr e = error_;
    error_ = nullptr;
    std::rethrow_exception(e);
  }
  return std::move(plan_);
}

void Planner::Serve() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    cv_.wait(lock, [this] { return stop_ || asked_; });
    if (stop_) return;
    asked_ = false;
    // the solve runs unlocked, on the request's own copies
    const Backbone curve = std::move(curve_);
    const Pose base = base_;
    const std::vector<double> previous = std::move(previous_);
    const long tick = tick_;
    lock.unlock();
    Plan plan;
    std::exception_ptr error;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      plan.result = solve_(scheme_, curve, base, previous.empty() ? nullptr : &previous);
    } catch (...) {
      error = std::current_exception();
    }
    plan.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    plan.asked_tick = tick;
    lock.lock();
    plan_ = std::move(plan);
    error_ = error;
    done_ = true;
    cv_.notify_all();
  }
}

}  // namespace hyperfit
