#include "hyperfit/dist/mpi_executor.h"

#include <mpi.h>
#include <sched.h>
#include <signal.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <map>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace hyperfit {
namespace {

using Clock = std::chrono::steady_clock;

constexpr int kRequestTag = 11, kReplyTag = 12;
constexpr std::uint32_t kMagic = 0x68664d31;  // "hfM1"

// what rank 0 asks, and what a rank answers
enum Kind : std::uint32_t {
  kSurveyCall = 1,
  kSolveCall = 2,
  kPing = 3,
  kStop = 4,
  kShootingSetup = 5,  // the whole-body method's setup: tasks and curve (no answer)
  kShootingCall = 6,
  kSurveyAnswer = 11,
  kSolutionAnswer = 12,
  kErrorAnswer = 13,
  kPong = 14,
  kShootingAnswer = 15,
};

struct RequestHeader {
  std::uint32_t magic = kMagic;
  std::uint32_t kind = 0;
  std::uint64_t id = 0;
};

// every answer carries the rank's own counters, so rank 0 always has them without asking
struct ReplyHeader {
  std::uint32_t magic = kMagic;
  std::uint32_t kind = 0;
  std::uint64_t id = 0;
  double cpu_seconds = 0;
  double controller_cpu_seconds = 0;
  double service_seconds = 0;
  std::int64_t messages_sent = 0;
  std::int64_t bytes_sent = 0;
};

double Since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double ProcessCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

template <class H>
std::vector<std::uint8_t> WithHeader(const H& h, const std::vector<std::uint8_t>& payload) {
  std::vector<std::uint8_t> b(sizeof(H) + payload.size());
  std::memcpy(b.data(), &h, sizeof(H));
  if (!payload.empty()) std::memcpy(b.data() + sizeof(H), payload.data(), payload.size());
  return b;
}

template <class H>
bool ReadHeader(const std::vector<std::uint8_t>& b, H* h) {
  if (b.size() < sizeof(H)) return false;
  std::memcpy(h, b.data(), sizeof(H));
  return h->magic == kMagic;
}

std::string MpiError(int code) {
  char s[MPI_MAX_ERROR_STRING];
  int n = 0;
  MPI_Error_string(code, s, &n);
  return std::string(s, static_cast<size_t>(std::max(0, n)));
}

// Waiting: yield for the first millisecond, then sleep a little, longer once idle (idle ranks
// leave the cores to the others; on a busy machine a woken sleeper gets a core sooner than a
// yielding spinner: docs/distributed.md)
void Backoff(Clock::time_point since) {
  const double waited = Since(since);
  if (waited < 1e-3) {
    sched_yield();
  } else {
    const timespec ts{0, waited < 0.1 ? 50000 : 500000};
    nanosleep(&ts, nullptr);
  }
}

// the test hook: what to do on which call of this rank
struct Fault {
  enum { kNone, kDelay, kKill } what = kNone;
  long call = 0;
  double seconds = 0;
};

Fault FaultFor(int rank) {
  Fault f;
  const char* env = std::getenv("HYPERFIT_MPI_FAULT");
  if (!env || !*env) return f;
  std::string s(env);
  for (char& c : s)
    if (c == ':') c = ' ';
  std::istringstream in(s);
  std::string what;
  int r = -1;
  in >> what >> r >> f.call;
  if (what == "delay") in >> f.seconds;
  if (r != rank || f.call < 1) return Fault();
  f.what = what == "delay" ? Fault::kDelay : what == "kill" ? Fault::kKill : Fault::kNone;
  return f;
}

std::vector<int> g_pids;  // per rank, on rank 0: the process id if on rank 0's host, else 0

}  // namespace

struct MpiExecutor::Send {
  std::vector<std::uint8_t> bytes;
  MPI_Request request = MPI_REQUEST_NULL;
};

MpiSession::MpiSession(int* argc, char*** argv) {
  int initialized = 0;
  MPI_Initialized(&initialized);
  if (initialized) throw std::runtime_error("--mpi: MPI is already initialized");
  int provided = 0;
  if (MPI_Init_thread(argc, argv, MPI_THREAD_SERIALIZED, &provided) != MPI_SUCCESS)
    throw std::runtime_error("--mpi: MPI_Init_thread failed");
  if (provided < MPI_THREAD_SERIALIZED) {
    MPI_Finalize();
    throw std::runtime_error("--mpi: this MPI library does not support MPI_THREAD_SERIALIZED");
  }
  // errors come back as codes (a gone peer is reported, not fatal to every rank)
  MPI_Comm_set_errhandler(MPI_COMM_WORLD, MPI_ERRORS_RETURN);
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  // who runs where: rank 0 can tell a dead process on its own host from a slow one
  struct Where {
    int pid;
    char host[64];
  } me{};
  me.pid = static_cast<int>(::getpid());
  gethostname(me.host, sizeof me.host - 1);
  std::vector<Where> all(rank_ == 0 ? size_ : 0);
  MPI_Gather(&me, sizeof me, MPI_BYTE, all.data(), sizeof me, MPI_BYTE, 0, MPI_COMM_WORLD);
  if (rank_ == 0) {
    g_pids.assign(size_, 0);
    for (int r = 1; r < size_; ++r)
      if (std::strncmp(all[r].host, me.host, sizeof me.host) == 0) g_pids[r] = all[r].pid;
  }
}

MpiSession::~MpiSession() {
  if (rank_ == 0) {
    if (executor_) {
      try {
        executor_->Stop();  // (not to a gone rank)
      } catch (const std::exception&) {
        abandoned_ = true;
      }
    } else {
      // no executor was made (bad input before the solve): the ranks still wait for the stop
      RequestHeader h;
      h.kind = kStop;
      const std::vector<std::uint8_t> b = WithHeader(h, {});
      for (int r = 1; r < size_; ++r)
        MPI_Send(b.data(), static_cast<int>(b.size()), MPI_BYTE, r, kRequestTag, MPI_COMM_WORLD);
    }
    if (executor_ && executor_->lost()) abandoned_ = true;
  }
  executor_.reset();
  // with a rank gone MPI_Finalize would wait for it. Rank 0 (its log written, its error
  // printed) ends the job with exit code 1, the other ranks just leave
  if (rank_ == 0 && abandoned_) MPI_Abort(MPI_COMM_WORLD, 1);
  if (!abandoned_) MPI_Finalize();
}

std::shared_ptr<MpiExecutor> MpiSession::Executor(int modules, const MpiOptions& options) {
  if (rank_ != 0) throw std::logic_error("MpiSession::Executor: only rank 0 runs the main controller");
  if (size_ < 2)
    throw std::invalid_argument("--mpi: needs at least 2 ranks (rank 0 the main controller, the others the module "
                                "controllers): run it as mpirun -n N with N >= 2");
  if (executor_) throw std::logic_error("MpiSession::Executor: one executor per session");
  executor_ = std::make_shared<MpiExecutor>(size_, modules, options);
  return executor_;
}

namespace {

// A module rank's controllers: the modular method's (one for any task) and the whole-body
// method's (one per module of this rank, for the setup it was last sent)
class RankControllers {
 public:
  RankControllers(int rank, int ranks) : rank_(rank), ranks_(ranks) {}
  // the answer's kind and payload to a call
  std::uint32_t Answer(std::uint32_t kind, const std::vector<std::uint8_t>& in, std::vector<std::uint8_t>* out) {
    try {
      return kind == kShootingCall ? Shoot(in, out) : Module(kind == kSurveyCall, in, out);
    } catch (const std::exception& e) {
      const std::string why = "module rank " + std::to_string(rank_) + ": " + e.what();
      out->assign(why.begin(), why.end());
      return kErrorAnswer;
    }
  }
  // a new whole-body setup: the workers of this rank's modules (the oldest setup dropped
  // when kKeptSetups are kept)
  void Setup(const std::vector<std::uint8_t>& in) {
    Kept k;
    k.setup = std::make_unique<wholebody::ShootingSetup>(wholebody::DecodeSetup(in));
    for (int j = 0; j < static_cast<int>(k.setup->tasks.size()); ++j)
      k.workers.push_back(Mine(j) ? std::make_unique<wholebody::ShootingWorker>(*k.setup, j) : nullptr);
    const std::uint64_t id = k.setup->id;
    setups_[id] = std::move(k);
    if (static_cast<int>(setups_.size()) > wholebody::kKeptSetups) setups_.erase(setups_.begin());
  }
  double controller_cpu = 0;

 private:
  bool Mine(int module) const { return 1 + module % (ranks_ - 1) == rank_; }
  std::uint32_t Module(bool survey, const std::vector<std::uint8_t>& in, std::vector<std::uint8_t>* out) {
    const ModuleTask task = DecodeTask(in);
    if (!Mine(task.index)) throw std::invalid_argument("module " + std::to_string(task.index) + " is not this rank's");
    const double c0 = ThreadCpuSeconds();
    const ModuleReply reply = RunModuleCall(controller_, survey ? ModuleCall::kSurvey : ModuleCall::kSolve, task);
    controller_cpu += ThreadCpuSeconds() - c0;
    if (!reply.ok) {
      out->assign(reply.error.begin(), reply.error.end());  // the controller's own words
      return kErrorAnswer;
    }
    *out = survey ? Encode(reply.survey) : Encode(reply.solution);
    return survey ? kSurveyAnswer : kSolutionAnswer;
  }
  std::uint32_t Shoot(const std::vector<std::uint8_t>& in, std::vector<std::uint8_t>* out) {
    const wholebody::ShootingCall call = wholebody::DecodeCall(in);
    const int j = call.module;
    const auto kept = setups_.find(call.setup);
    if (kept == setups_.end() || j < 0 || j >= static_cast<int>(kept->second.workers.size()) ||
        !kept->second.workers[j])
      throw std::invalid_argument("module " + std::to_string(j + 1) + " is not this rank's in its setup");
    const wholebody::ShootingReply reply = kept->second.workers[j]->Answer(call);
    controller_cpu += reply.load.cpu_seconds;
    *out = wholebody::Encode(reply);
    return kShootingAnswer;
  }
  struct Kept {
    std::unique_ptr<wholebody::ShootingSetup> setup;
    std::vector<std::unique_ptr<wholebody::ShootingWorker>> workers;  // per module: this rank's
  };
  const int rank_, ranks_;
  ModuleController controller_;
  std::map<std::uint64_t, Kept> setups_;  // by id: the oldest first
};

}  // namespace

namespace {

// one look for a request from rank 0: 1 when `in` holds one, 0 when none has come, -1 on an
// MPI error
int ReceiveRequest(std::vector<std::uint8_t>* in) {
  int flag = 0;
  MPI_Status st;
  if (MPI_Iprobe(0, kRequestTag, MPI_COMM_WORLD, &flag, &st) != MPI_SUCCESS) return -1;
  if (!flag) return 0;
  int n = 0;
  MPI_Get_count(&st, MPI_BYTE, &n);
  in->resize(static_cast<size_t>(std::max(0, n)));
  return MPI_Recv(in->data(), n, MPI_BYTE, 0, kRequestTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE) == MPI_SUCCESS ? 1 : -1;
}

// a module rank's answers so far, which every answer carries
struct Sent {
  std::int64_t messages = 0, bytes = 0;
};

// the answer to rank 0 with the rank's counters; false on an MPI error
bool SendReply(ReplyHeader rp, const std::vector<std::uint8_t>& payload, Sent* sent) {
  ++sent->messages;
  sent->bytes += static_cast<std::int64_t>(sizeof rp + payload.size());
  rp.messages_sent = sent->messages;
  rp.bytes_sent = sent->bytes;
  const std::vector<std::uint8_t> out = WithHeader(rp, payload);
  return MPI_Send(out.data(), static_cast<int>(out.size()), MPI_BYTE, 0, kReplyTag, MPI_COMM_WORLD) == MPI_SUCCESS;
}

}  // namespace

int MpiSession::Serve() {
  RankControllers controllers(rank_, size_);
  const Fault fault = FaultFor(rank_);
  long calls = 0;
  Sent sent;
  std::vector<std::uint8_t> in;
  Clock::time_point last = Clock::now();
  for (;;) {
    const int got = ReceiveRequest(&in);
    if (got < 0) return 1;
    if (got == 0) {
      Backoff(last);
      continue;
    }
    const Clock::time_point t0 = Clock::now();
    RequestHeader rq;
    ReplyHeader rp;
    std::vector<std::uint8_t> payload;
    const bool request = ReadHeader(in, &rq);
    const std::vector<std::uint8_t> body(in.begin() + (request ? sizeof rq : 0), in.end());
    if (!request) {
      rp.kind = kErrorAnswer;
      const std::string why = "module rank " + std::to_string(rank_) + ": a message that is not a request";
      payload.assign(why.begin(), why.end());
    } else if (rq.kind == kStop) {
      // id 1: a rank is gone, and MPI_Finalize would wait for it
      if (rq.id == 1) abandoned_ = true;
      return 0;
    } else if (rq.kind == kShootingSetup) {
      try {
        controllers.Setup(body);
      } catch (const std::exception&) {
        // the calls of this setup will say so
      }
      continue;
    } else if (rq.kind == kPing) {
      rp.kind = kPong;
    } else {
      ++calls;
      if (fault.what == Fault::kKill && calls == fault.call) ::kill(::getpid(), SIGKILL);
      if (fault.what == Fault::kDelay && calls == fault.call)
        std::this_thread::sleep_for(std::chrono::duration<double>(fault.seconds));
      rp.kind = controllers.Answer(rq.kind, body, &payload);
    }
    rp.id = rq.id;
    rp.cpu_seconds = ProcessCpuSeconds();
    rp.controller_cpu_seconds = controllers.controller_cpu;
    rp.service_seconds = Since(t0);
    if (!SendReply(rp, payload, &sent)) return 1;
    last = Clock::now();
  }
}

MpiExecutor::MpiExecutor(int ranks, int modules, const MpiOptions& options)
    : ranks_(ranks), modules_(modules), options_(options) {
  if (ranks_ < 2) throw std::invalid_argument("MpiExecutor: needs at least 2 ranks");
  if (!(options_.deadline_seconds > 0) || !(options_.lost_seconds > 0))
    throw std::invalid_argument("--mpi-deadline: must be positive");
  stats_.resize(ranks_);
  for (int r = 0; r < ranks_; ++r) stats_[r].rank = r;
  for (int j = 0; j < modules_; ++j) stats_[RankOf(j)].modules.push_back(j);
  late_open_.assign(ranks_, 0);
  pids_ = g_pids;
  pids_.resize(ranks_, 0);
  tick_late_.assign(modules_, 0);
  late_ticks_.assign(modules_, 0);
  Ping();
  tick_base_ = stats_;
  main_cpu_base_ = ProcessCpuSeconds();
}

MpiExecutor::~MpiExecutor() {
  // a send still out (to a gone rank) keeps its buffer: MPI may still read it
  for (auto& s : sends_)
    if (s->request != MPI_REQUEST_NULL) {
      int done = 0;
      MPI_Test(&s->request, &done, MPI_STATUS_IGNORE);
      if (!done) {
        MPI_Request_free(&s->request);
        static_cast<void>(s.release());
      }
    }
}

void MpiExecutor::Post(int rank, std::vector<std::uint8_t> bytes) {
  auto s = std::make_unique<Send>();
  s->bytes = std::move(bytes);
  const int rc = MPI_Isend(s->bytes.data(), static_cast<int>(s->bytes.size()), MPI_BYTE, rank, kRequestTag,
                           MPI_COMM_WORLD, &s->request);
  if (rc != MPI_SUCCESS) Lose("cannot send to module rank " + std::to_string(rank) + ": " + MpiError(rc));
  ++stats_[0].messages_to;
  stats_[0].bytes_to += static_cast<long>(s->bytes.size());
  ++stats_[rank].messages_to;
  stats_[rank].bytes_to += static_cast<long>(s->bytes.size());
  sends_.push_back(std::move(s));
}

void MpiExecutor::ReapSends() {
  for (auto& s : sends_) {
    int done = 0;
    MPI_Status st;
    const int rc = MPI_Test(&s->request, &done, &st);
    if (rc != MPI_SUCCESS) Lose("a send to a module rank failed: " + MpiError(rc));
  }
  sends_.erase(std::remove_if(sends_.begin(), sends_.end(), [](const std::unique_ptr<Send>& s) { return s->request == MPI_REQUEST_NULL; }),
               sends_.end());
}

void MpiExecutor::Lose(const std::string& why) {
  if (lost_.empty()) lost_ = why;
  throw ModuleControllerLost(lost_);
}

void MpiExecutor::Ping() {
  // a few round trips of an empty message to every rank, one rank at a time
  const std::lock_guard<std::mutex> lock(mutex_);
  for (int r = 1; r < ranks_; ++r)
    for (int k = 0; k < options_.pings; ++k) {
      RequestHeader h;
      h.kind = kPing;
      h.id = next_id_++;
      open_[h.id] = {r, -1, Clock::now(), false};
      const Clock::time_point t0 = Clock::now();
      Post(r, WithHeader(h, {}));
      while (open_.count(h.id)) {
        if (!PollOnce()) {
          ReapSends();
          if (Since(t0) > options_.lost_seconds) Lose("module rank " + std::to_string(r) + " does not answer");
          Backoff(t0);
        }
      }
      stats_[r].ping_seconds.push_back(Since(t0));
      arrived_.erase(h.id);
    }
}

bool MpiExecutor::PollOnce() {
  int flag = 0;
  MPI_Status st;
  int rc = MPI_Iprobe(MPI_ANY_SOURCE, kReplyTag, MPI_COMM_WORLD, &flag, &st);
  if (rc != MPI_SUCCESS) Lose("waiting for the module ranks: " + MpiError(rc));
  if (!flag) return false;
  const int from = st.MPI_SOURCE;
  int n = 0;
  MPI_Get_count(&st, MPI_BYTE, &n);
  std::vector<std::uint8_t> b(static_cast<size_t>(std::max(0, n)));
  rc = MPI_Recv(b.data(), n, MPI_BYTE, from, kReplyTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  if (rc != MPI_SUCCESS) Lose("receiving from module rank " + std::to_string(from) + ": " + MpiError(rc));
  ReplyHeader h;
  if (from <= 0 || from >= ranks_ || !ReadHeader(b, &h)) return true;  // not ours: dropped
  MpiRankStats& s = stats_[from];
  ++s.messages_from;
  s.bytes_from += n;
  ++stats_[0].messages_from;
  stats_[0].bytes_from += n;
  s.cpu_seconds = h.cpu_seconds;
  s.controller_cpu_seconds = h.controller_cpu_seconds;
  s.messages_sent = h.messages_sent;
  s.bytes_sent = h.bytes_sent;
  const auto it = open_.find(h.id);
  if (it == open_.end()) return true;
  if (it->second.abandoned) {
    --late_open_[from];  // the late answer: its call has already failed
  } else {
    if (h.kind != kPong) {
      s.round_trip_seconds += Since(it->second.sent);
      s.service_seconds += h.service_seconds;
      ++s.answered;
    }
    arrived_[h.id] = std::move(b);
  }
  open_.erase(it);
  return true;
}

void MpiExecutor::CheckLost() {
  static thread_local Clock::time_point last_pid_check;
  const bool check_pids = Since(last_pid_check) > 0.02;
  if (check_pids) last_pid_check = Clock::now();
  std::vector<char> waiting(ranks_, 0);
  for (const auto& [id, o] : open_) {
    waiting[o.rank] = 1;
    if (o.abandoned && Since(o.sent) > options_.lost_seconds)
      Lose("module rank " + std::to_string(o.rank) + " (module " + std::to_string(o.module + 1) + ") gave no answer for " +
           std::to_string(options_.lost_seconds) + " s");
  }
  if (!check_pids) return;
  for (int r = 1; r < ranks_; ++r)
    if (waiting[r] && pids_[r] > 0 && ::kill(pids_[r], 0) != 0 && errno == ESRCH)
      Lose("module rank " + std::to_string(r) + " is gone (its process " + std::to_string(pids_[r]) + " has ended)");
}

std::vector<MpiExecutor::Answer> MpiExecutor::Exchange(std::uint32_t kind, const std::vector<Request>& requests,
                                                      std::unique_lock<std::mutex>& lock) {
  std::vector<Answer> answers(requests.size());
  std::vector<std::uint64_t> want(requests.size(), 0);
  size_t left = 0;
  for (size_t i = 0; i < requests.size(); ++i) {
    const int module = requests[i].module;
    if (module < 0 || module >= modules_) {
      answers[i].error = "module " + std::to_string(module) + " has no rank";
      continue;
    }
    const int rank = RankOf(module);
    if (late_open_[rank] > 0) {
      // its earlier answer is still out: this one would be as late
      answers[i].error = "module rank " + std::to_string(rank) + " is late (an earlier answer missed its deadline)";
      MarkLate(rank, module);
      continue;
    }
    RequestHeader h;
    h.kind = kind;
    h.id = next_id_++;
    open_[h.id] = {rank, module, Clock::now(), false};
    Post(rank, WithHeader(h, requests[i].bytes));
    ++stats_[rank].requests;
    want[i] = h.id;
    ++left;
  }
  const Clock::time_point t0 = Clock::now();
  while (left > 0) {
    bool progressed = PollOnce();
    for (size_t i = 0; i < want.size(); ++i) {
      if (want[i] == 0 || !Collect(want[i], &answers[i])) continue;
      want[i] = 0;
      --left;
      progressed = true;
    }
    if (left == 0) break;
    ReapSends();
    CheckLost();
    if (!progressed) {
      lock.unlock();
      Backoff(t0);
      lock.lock();
    }
  }
  ReapSends();
  return answers;
}

bool MpiExecutor::Collect(std::uint64_t id, Answer* answer) {
  const auto a = arrived_.find(id);
  if (a != arrived_.end()) {
    ReplyHeader h;
    ReadHeader(a->second, &h);
    answer->kind = h.kind;
    answer->payload.assign(a->second.begin() + sizeof h, a->second.end());
    if (h.kind == kErrorAnswer) answer->error.assign(answer->payload.begin(), answer->payload.end());
    arrived_.erase(a);
    return true;
  }
  const auto o = open_.find(id);
  if (o == open_.end() || Since(o->second.sent) <= options_.deadline_seconds) return false;
  o->second.abandoned = true;
  const int rank = o->second.rank;
  ++late_open_[rank];
  MarkLate(rank, o->second.module);
  answer->error = "module rank " + std::to_string(rank) + " missed its deadline (" +
                  std::to_string(options_.deadline_seconds) + " s)";
  return true;
}

void MpiExecutor::MarkLate(int rank, int module) {
  ++stats_[rank].late;
  ++tick_late_calls_;
  tick_late_[module] = 1;
}

std::vector<ModuleReply> MpiExecutor::Run(ModuleCall call, const std::vector<const ModuleTask*>& tasks, int) {
  std::vector<Request> requests;
  for (const ModuleTask* t : tasks) requests.push_back({t->index, Encode(*t)});
  std::unique_lock<std::mutex> lock(mutex_);
  if (!lost_.empty()) throw ModuleControllerLost(lost_);
  const std::vector<Answer> answers = Exchange(call == ModuleCall::kSurvey ? kSurveyCall : kSolveCall, requests, lock);
  std::vector<ModuleReply> replies(tasks.size());
  for (size_t i = 0; i < answers.size(); ++i) {
    const Answer& a = answers[i];
    ModuleReply& r = replies[i];
    r.error = a.error;
    if (!a.error.empty()) continue;
    try {
      if (a.kind == kSurveyAnswer) {
        r.survey = DecodeSurvey(a.payload);
        r.ok = true;
      } else if (a.kind == kSolutionAnswer) {
        r.solution = DecodeSolution(a.payload);
        r.ok = true;
      } else {
        r.error = "module rank answer: not a survey or a solution";
      }
    } catch (const std::exception& e) {
      r.error = std::string("module rank answer: ") + e.what();
    }
  }
  return replies;
}

void MpiExecutor::Shoot(const wholebody::ShootingSetup& setup, const std::vector<wholebody::ShootingCall>& calls,
                        std::vector<wholebody::ShootingReply>* replies) {
  std::vector<Request> requests;
  for (const wholebody::ShootingCall& c : calls) requests.push_back({c.module, wholebody::Encode(c)});
  std::unique_lock<std::mutex> lock(mutex_);
  if (!lost_.empty()) throw ModuleControllerLost(lost_);
  if (std::find(setups_sent_.begin(), setups_sent_.end(), setup.id) == setups_sent_.end()) {
    // every rank gets the setup once, before its calls (MPI keeps one sender's order): no answer
    RequestHeader h;
    h.kind = kShootingSetup;
    const std::vector<std::uint8_t> bytes = wholebody::Encode(setup);
    for (int r = 1; r < ranks_; ++r) {
      h.id = next_id_++;
      Post(r, WithHeader(h, bytes));
    }
    setups_sent_.push_back(setup.id);
    if (static_cast<int>(setups_sent_.size()) > wholebody::kKeptSetups) setups_sent_.pop_front();
  }
  const std::vector<Answer> answers = Exchange(kShootingCall, requests, lock);
  replies->assign(calls.size(), wholebody::ShootingReply{});
  for (size_t i = 0; i < answers.size(); ++i) {
    wholebody::ShootingReply& r = (*replies)[i];
    r.error = answers[i].error;
    if (!r.error.empty()) continue;
    try {
      if (answers[i].kind != kShootingAnswer) throw std::invalid_argument("not a whole-body answer");
      r = wholebody::DecodeReply(answers[i].payload);
    } catch (const std::exception& e) {
      r.ok = false;
      r.error = std::string("module rank answer: ") + e.what();
    }
  }
}

void MpiExecutor::Stop() {
  std::unique_lock<std::mutex> lock(mutex_);
  if (stopped_) return;
  stopped_ = true;
  if (lost_.empty()) {
    // the answers still out first (a rank busy answering would not see the stop)
    const Clock::time_point t0 = Clock::now();
    while (!open_.empty() && Since(t0) < options_.lost_seconds) {
      if (!PollOnce()) {
        ReapSends();
        CheckLost();
        Backoff(t0);
      }
    }
  }
  RequestHeader h;
  h.kind = kStop;
  h.id = lost_.empty() ? 0 : 1;  // 1: leave without MPI_Finalize (it would wait for the gone rank)
  for (int r = 1; r < ranks_; ++r) {
    bool gone = false;
    for (const auto& [id, o] : open_) gone = gone || o.rank == r;
    if (!gone) Post(r, WithHeader(h, {}));
  }
  const Clock::time_point t0 = Clock::now();
  const double wait = lost_.empty() ? 5.0 : 0.5;  // a send to a gone rank never completes
  while (!sends_.empty() && Since(t0) < wait) {
    ReapSends();
    if (!sends_.empty()) Backoff(t0);
  }
}

std::vector<MpiRankStats> MpiExecutor::Stats() const {
  const std::lock_guard<std::mutex> lock(mutex_);
  std::vector<MpiRankStats> s = stats_;
  s[0].cpu_seconds = ProcessCpuSeconds();
  s[0].messages_sent = s[0].messages_to;
  s[0].bytes_sent = s[0].bytes_to;
  return s;
}

nlohmann::ordered_json MpiExecutor::Report() const {
  using Json = nlohmann::ordered_json;
  const std::vector<MpiRankStats> all = Stats();
  std::vector<double> pings;
  for (const MpiRankStats& s : all) pings.insert(pings.end(), s.ping_seconds.begin(), s.ping_seconds.end());
  std::sort(pings.begin(), pings.end());
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const size_t h = v.size() / 2;
    return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
  };
  Json per = Json::array();
  for (const MpiRankStats& s : all) {
    Json r;
    r["rank"] = s.rank;
    r["role"] = s.rank == 0 ? "main controller" : "module controllers";
    if (s.rank > 0) {
      Json m = Json::array();
      for (int j : s.modules) m.push_back(j + 1);
      r["modules"] = m;  // 1-based
    }
    r["cpu_seconds"] = s.cpu_seconds;
    if (s.rank > 0) {
      r["controller_cpu_seconds"] = s.controller_cpu_seconds;
      r["calls"] = s.requests;
      r["late_calls"] = s.late;
      r["round_trip_mean_seconds"] = s.answered ? s.round_trip_seconds / s.answered : 0.0;
      r["service_mean_seconds"] = s.answered ? s.service_seconds / s.answered : 0.0;
      r["ping_median_seconds"] = median(s.ping_seconds);
    }
    r["messages_sent"] = s.rank == 0 ? s.messages_to : s.messages_sent;
    r["bytes_sent"] = s.rank == 0 ? s.bytes_to : s.bytes_sent;
    r["messages_received"] = s.rank == 0 ? s.messages_from : s.messages_to;
    r["bytes_received"] = s.rank == 0 ? s.bytes_from : s.bytes_to;
    per.push_back(r);
  }
  Json j;
  j["ranks"] = ranks_;
  j["assignment"] = "round-robin: module j (1-based) on rank 1 + (j - 1) mod (ranks - 1)";
  j["deadline_seconds"] = options_.deadline_seconds;
  j["lost_seconds"] = options_.lost_seconds;
  j["messages"] = all[0].messages_to + all[0].messages_from;
  j["bytes"] = all[0].bytes_to + all[0].bytes_from;
  j["ping_round_trip_seconds"] = {{"count", static_cast<long>(pings.size())},
                                  {"min", pings.empty() ? 0.0 : pings.front()},
                                  {"median", median(pings)},
                                  {"max", pings.empty() ? 0.0 : pings.back()}};
  j["per_rank"] = per;
  return j;
}

std::vector<std::string> MpiExecutor::TickColumns() const {
  std::vector<std::string> c{"mpi_messages", "mpi_bytes", "mpi_round_trip", "mpi_service", "mpi_late"};
  for (int j = 1; j <= modules_; ++j) c.push_back("mpi_late_module" + std::to_string(j));
  for (int r = 0; r < ranks_; ++r) c.push_back("mpi_cpu_rank" + std::to_string(r));
  return c;
}

std::vector<double> MpiExecutor::TickRow() {
  const std::lock_guard<std::mutex> lock(mutex_);
  std::vector<double> v;
  const MpiRankStats& a = stats_[0];
  const MpiRankStats& b = tick_base_[0];
  v.push_back(static_cast<double>(a.messages_to + a.messages_from - b.messages_to - b.messages_from));
  v.push_back(static_cast<double>(a.bytes_to + a.bytes_from - b.bytes_to - b.bytes_from));
  double rt = 0, sv = 0;
  long n = 0;
  for (int r = 1; r < ranks_; ++r) {
    rt += stats_[r].round_trip_seconds - tick_base_[r].round_trip_seconds;
    sv += stats_[r].service_seconds - tick_base_[r].service_seconds;
    n += stats_[r].answered - tick_base_[r].answered;
  }
  v.push_back(n ? rt / n : 0.0);
  v.push_back(n ? sv / n : 0.0);
  v.push_back(static_cast<double>(tick_late_calls_));
  for (int j = 0; j < modules_; ++j) {
    v.push_back(tick_late_[j]);
    late_ticks_[j] += tick_late_[j];
  }
  const double main_cpu = ProcessCpuSeconds();
  v.push_back(main_cpu - main_cpu_base_);
  main_cpu_base_ = main_cpu;
  for (int r = 1; r < ranks_; ++r) v.push_back(stats_[r].cpu_seconds - tick_base_[r].cpu_seconds);
  tick_base_ = stats_;
  tick_late_calls_ = 0;
  std::fill(tick_late_.begin(), tick_late_.end(), 0);
  return v;
}

}  // namespace hyperfit
