// The module controllers in other MPI processes. Rank 0 is the main controller (and the
// simulation of `hyperfit run`); every other rank runs the module controllers of the modules
// assigned to it (round-robin: module j on rank 1 + j mod (ranks - 1)) and holds nothing but
// the tasks it is sent. Rank 0 sends each call as a message (a small header and the task's
// bytes, hyperfit/scheme/task.h), the rank answers with the survey's or the solution's bytes;
// the scheme's pipeline is the one of the threaded solve, so the answers are the same bit for
// bit. A call not answered within its deadline fails (the scheme keeps the module's previous
// target) and the rank counts as late until its answers are in; a rank that is gone (its
// process died, or nothing came back for `lost_seconds`) ends the run (ModuleControllerLost).
// MPI itself stays in src/dist/mpi_executor.cc: this header needs no mpi.h.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "hyperfit/scheme/executor.h"

namespace hyperfit {

/// Settings of the MPI executor.
struct MpiOptions {
  double deadline_seconds = 10;  // a call's answer must be back within this (wall, from the send)
  double lost_seconds = 30;      // a rank with no answer for this long is taken as gone
  int pings = 20;                // round trips of an empty message per rank at the start
};

/// What rank 0 counted of one rank, since the start (rank 0's own row: its sends and receives).
struct MpiRankStats {
  int rank = 0;
  std::vector<int> modules;             // 0-based modules this rank runs
  long requests = 0;                    // calls sent to it
  long late = 0;                        // calls that missed their deadline
  long messages_to = 0, bytes_to = 0;   // sent by rank 0 to it (requests, pings, stop)
  long messages_from = 0, bytes_from = 0;  // received by rank 0 from it (answers, pongs)
  double round_trip_seconds = 0;        // sum over answered calls: send to answer, wall
  double service_seconds = 0;           // ... of which the rank spent handling the call
  long answered = 0;
  // as the rank itself last reported them (in every answer)
  double cpu_seconds = 0;               // the rank's process CPU time
  double controller_cpu_seconds = 0;    // ... of which in module-controller calls
  long messages_sent = 0, bytes_sent = 0;
  std::vector<double> ping_seconds;     // the start's round trips of an empty message
};

/// One MPI process of `hyperfit ... --mpi`: MPI_Init_thread in the constructor, MPI_Finalize
/// in the destructor (rank 0 first sends every other rank the stop; with a rank gone, rank 0
/// leaves without MPI_Finalize, which would wait for it). Throws std::runtime_error when MPI
/// cannot start.
class MpiSession {
 public:
  MpiSession(int* argc, char*** argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }

  /// A rank other than 0: answers calls until rank 0's stop; returns the exit code (0; 1 when
  /// rank 0 is gone). The fault-injection hook for the tests: the environment variable
  /// HYPERFIT_MPI_FAULT = "delay:RANK:CALL:SECONDS" (the rank sleeps before answering its
  /// CALL-th call, 1-based) or "kill:RANK:CALL" (the rank kills itself with SIGKILL on it).
  int Serve();

  /// Rank 0: the executor over ranks 1 .. size - 1 for a robot of `modules` modules. Throws
  /// std::invalid_argument with fewer than 2 ranks.
  std::shared_ptr<class MpiExecutor> Executor(int modules, const MpiOptions& options);

 private:
  int rank_ = 0, size_ = 1;
  bool abandoned_ = false;
  std::shared_ptr<class MpiExecutor> executor_;
};

class MpiExecutor : public ModuleExecutor {
 public:
  MpiExecutor(int ranks, int modules, const MpiOptions& options);
  ~MpiExecutor() override;
  std::vector<ModuleReply> Run(ModuleCall call, const std::vector<const ModuleTask*>& tasks, int worker) override;
  void Shoot(const wholebody::ShootingSetup& setup, const std::vector<wholebody::ShootingCall>& calls,
             std::vector<wholebody::ShootingReply>* replies) override;

  int RankOf(int module) const { return 1 + module % (ranks_ - 1); }
  int ranks() const { return ranks_; }
  const MpiOptions& options() const { return options_; }
  /// Sends every rank the stop, after the answers still out (at most lost_seconds).
  void Stop();
  /// Whether a rank is gone, and which.
  bool lost() const { return !lost_.empty(); }

  /// Per rank, rank 0 first.
  std::vector<MpiRankStats> Stats() const;
  /// The `mpi` block of a report: ranks, assignment, deadline, per rank its load, messages and
  /// bytes, round trips, pings.
  nlohmann::ordered_json Report() const;

  /// A moving run's per-tick columns: messages and bytes both ways, the calls' mean round trip
  /// and service time, the calls that missed their deadline, per module whether it did, per
  /// rank its CPU time; TickRow() gives the values since the previous TickRow().
  std::vector<std::string> TickColumns() const;
  std::vector<double> TickRow();
  /// Per module (0-based), the ticks (TickRow calls) on which it missed a deadline.
  const std::vector<long>& late_ticks() const { return late_ticks_; }

 private:
  struct Open {
    int rank = 0;
    int module = 0;
    std::chrono::steady_clock::time_point sent;
    bool abandoned = false;  // its deadline passed: the answer is dropped when it comes
  };
  struct Send;
  struct Request {
    int module = 0;
    std::vector<std::uint8_t> bytes;  // the call's payload
  };
  struct Answer {
    std::uint32_t kind = 0;
    std::vector<std::uint8_t> payload;
    std::string error;  // not empty: no answer (late, gone, or the controller's error)
  };
  // posts each request to its module's rank and waits for every answer or its deadline
  // (under mutex_, held by `lock`, released while waiting)
  std::vector<Answer> Exchange(std::uint32_t kind, const std::vector<Request>& requests,
                               std::unique_lock<std::mutex>& lock);
  // the answer to request `id` when it has come or its deadline has passed (under mutex_)
  bool Collect(std::uint64_t id, Answer* answer);
  void MarkLate(int rank, int module);  // a call of `module` had no answer in time
  // one look for an answer (under mutex_); true if one came
  bool PollOnce();
  // frees the sends MPI is done with (under mutex_)
  void ReapSends();
  // throws ModuleControllerLost when a late rank has been silent too long or its process is
  // gone (under mutex_)
  void CheckLost();
  [[noreturn]] void Lose(const std::string& why);
  void Post(int rank, std::vector<std::uint8_t> bytes);
  void Ping();

  const int ranks_, modules_;
  const MpiOptions options_;
  mutable std::mutex mutex_;
  std::uint64_t next_id_ = 1;
  std::map<std::uint64_t, Open> open_;
  std::map<std::uint64_t, std::vector<std::uint8_t>> arrived_;  // answers for their caller
  std::vector<std::unique_ptr<Send>> sends_;
  std::vector<MpiRankStats> stats_;
  std::vector<int> late_open_;   // per rank: abandoned calls still out
  std::vector<int> pids_;        // per rank: its process id, on this host (else 0)
  std::string lost_;
  bool stopped_ = false;
  std::deque<std::uint64_t> setups_sent_;  // the whole-body setups the ranks keep (kKeptSetups)
  // the tick's counters
  std::vector<MpiRankStats> tick_base_;
  std::vector<char> tick_late_;  // per module
  std::vector<long> late_ticks_;
  long tick_late_calls_ = 0;
  double main_cpu_base_ = 0;
};

}  // namespace hyperfit
