// What the two `hyperfit study` variants share: the setup, the job loop and the report parts.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "app/commands.h"
#include "app/study.h"
#include "hyperfit/io/report.h"

namespace hyperfit {

/// The robot, the settings and how the work is shared.
struct StudySetup {
  Problem problem;
  SchemeParams params;  // the scenario's, with the options' overrides and threads
  int jobs = 1;         // curves solved at the same time
  double robot_length = 0;
};

/// Loads the scenario with the options' overrides; the base at each curve's start.
StudySetup SetUpStudy(const StudyOptions& o);

/// Checks that --json names a file that can be written; throws BadInput.
void CheckJsonOption(const std::string& json);

/// The p-quantile (0..1) of `v`, linearly interpolated; NaN if empty.
double Percentile(std::vector<double> v, double p);

/// Mean, p10, median, p90, p99 and max of `v` (null where not finite).
Json Distribution(const std::vector<double>& v);

/// `x`, or null if not finite.
Json Finite(double x);

/// A pose as {"pos": [x, y, z], "quat": [w, x, y, z]}.
Json PoseJson(const Pose& X);

/// `hyperfit study --reachable` (StudyCommand's, its options checked).
int ReachableStudy(const StudyOptions& o);

/// Throws BadInput for options `hyperfit study --reachable` does not take or values out of range.
void CheckReachableOptions(const StudyOptions& o);

/// Calls work(state, i) for every i in [0, count) on `jobs` threads, each thread with its own
/// state from make() (its schemes); with `progress`, a line on stderr counting the items.
/// Returns the wall time (s).
template <typename Make, typename Work>
double ForEachOnJobs(int count, int jobs, bool progress, Make make, Work work) {
  const auto t0 = std::chrono::steady_clock::now();
  std::atomic<int> next{0}, done{0};
  std::mutex progress_mutex;
  auto worker = [&] {
    auto state = make();
    for (int i = next++; i < count; i = next++) {
      work(state, i);
      const int d = ++done;
      if (!progress) continue;
      std::lock_guard<std::mutex> lock(progress_mutex);
      std::fprintf(stderr, "\rstudy: %d / %d curves", d, count);
      std::fflush(stderr);
    }
  };
  std::vector<std::thread> threads;
  for (int t = 1; t < jobs; ++t) threads.emplace_back(worker);
  worker();
  for (std::thread& t : threads) t.join();
  if (progress) std::fprintf(stderr, "\n");
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace hyperfit
