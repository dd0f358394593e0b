#include "hyperfit/scheme/task.h"

#include "hyperfit/scheme/wholebody/call.h"

#include <time.h>

#include <cstring>
#include <limits>
#include <stdexcept>
#include <type_traits>

namespace hyperfit {

const char* ToString(SolveStatus s) {
  switch (s) {
    case SolveStatus::kConverged: return "converged";
    case SolveStatus::kMaxIterations: return "max_iterations";
    case SolveStatus::kUnreachable: return "unreachable";
    case SolveStatus::kSingular: return "singular";
    case SolveStatus::kNotRun: return "not_run";
    case SolveStatus::kFailed: return "failed";
  }
  return "?";
}

const char* ToString(ModuleKind k) {
  switch (k) {
    case ModuleKind::kFull: return "full";
    case ModuleKind::kPartial: return "partial";
    case ModuleKind::kUncontrolled: return "uncontrolled";
  }
  return "?";
}

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

namespace {

// a tag per value type, so bytes of one are never read as another
constexpr std::uint32_t kTaskTag = 0x68667431, kSurveyTag = 0x68667332, kSolutionTag = 0x68667333;
constexpr std::uint32_t kSetupTag = 0x68667734, kCallTag = 0x68667735, kReplyTag = 0x68667736;
constexpr int kMaxItems = 1 << 24;  // a sanity bound on any list in a message

// Every value's fields, listed once for both directions: `a(x)` writes x, or reads into it.
template <class A>
void Fields(A& a, EndFrame& e) {
  a(e.index), a(e.frame);
}
template <class A>
void Fields(A& a, Load& l) {
  a(l.cpu_seconds), a(l.evaluations);
}
template <class A>
void Fields(A& a, ModuleSettings& s) {
  a(s.fit.k), a(s.fit.commit), a(s.fit.q_min), a(s.fit.q_max), a(s.fit.step), a(s.fit.prune);
  a(s.wln.bounded), a(s.wln.weighted), a(s.wln.max_iterations), a(s.wln.tol_pos), a(s.wln.tol_rot);
  a(s.wln.give_up_iteration), a(s.wln.give_up_error);
  a(s.refine.iterations), a(s.refine.starts);
  a(s.fit_stage), a(s.wln_stage), a(s.refine_stage), a(s.free_end_roll);
}
template <class A>
void Fields(A& a, ModuleTask& t) {
  a(t.index), a(t.kind), a(t.chain), a(t.stretch), a(t.starts), a(t.ends), a(t.start_fits), a(t.settings);
  a(t.q_fit), a(t.q_seed), a(t.near_arcs), a(t.inject_fault);
}
template <class A>
void Fields(A& a, Edge& e) {
  a(e.start), a(e.end), a(e.cost), a(e.q), a(e.reached);
}
template <class A>
void Fields(A& a, Survey& s) {
  a(s.index), a(s.fits), a(s.edges), a(s.tests), a(s.load);
}
template <class A>
void Fields(A& a, ModuleSolution& s) {
  a(s.index), a(s.q_fit), a(s.q), a(s.status), a(s.fit_cost), a(s.wln_iterations), a(s.refine_iterations);
  a(s.starts), a(s.shape_cost_fit), a(s.shape_cost), a(s.pos_error), a(s.rot_error), a(s.repaired);
  a(s.near_arcs), a(s.message), a(s.load);
}

template <class A>
void Fields(A& a, FitParams& f) {
  a(f.k), a(f.commit), a(f.q_min), a(f.q_max), a(f.step), a(f.prune);
}
template <class A>
void Fields(A& a, wholebody::ShootingTask& t) {
  a(t.index), a(t.chain), a(t.active), a(t.last), a(t.tip_scale);
}
template <class A>
void Fields(A& a, wholebody::ShootingState& s) {
  a(s.start), a(s.end), a(s.q), a(s.q_prev), a(s.proximal);
  for (int& n : s.near) a(n);
}
template <class A>
void Fields(A& a, wholebody::ModuleModel& m) {
  a(m.cost), a(m.shape), a(m.H), a(m.b), a(m.F), a(m.G), a(m.gap), a(m.tip_distance);
}
template <class A>
void Fields(A& a, wholebody::NodeValue& v) {
  a(v.Vxx), a(v.vx);
}
template <class A>
void Fields(A& a, wholebody::ModuleStep& s) {
  a(s.K), a(s.k), a(s.start), a(s.predicted);
}
template <class A>
void Fields(A& a, wholebody::ShootingSetup& s) {
  a(s.id), a(s.tasks_id), a(s.tasks), a(s.curve);
}
template <class A>
void Fields(A& a, wholebody::ShootingCall& c) {
  a(c.kind), a(c.setup), a(c.module), a(c.state), a(c.first), a(c.last), a(c.fit), a(c.fit_joints), a(c.alpha), a(c.dq);
  a(c.dx_start), a(c.dx_end), a(c.model), a(c.has_end), a(c.end), a(c.mu), a(c.tolerance), a(c.inject_fault);
}
template <class A>
void Fields(A& a, wholebody::ShootingReply& r) {
  a(r.ok), a(r.error), a(r.state), a(r.model), a(r.step), a(r.fit_end), a(r.fit_next), a(r.load);
}

class Writer {
 public:
  template <typename T>
  void operator()(const T& v) {
    if constexpr (std::is_enum_v<T>) {
      Raw(static_cast<std::int32_t>(v));
    } else if constexpr (std::is_same_v<T, bool>) {
      Raw(static_cast<std::uint8_t>(v));
    } else if constexpr (std::is_arithmetic_v<T>) {
      Raw(static_cast<std::conditional_t<std::is_integral_v<T>, std::int64_t, double>>(v));
    } else {
      Fields(*this, const_cast<T&>(v));  // (the fields are only read)
    }
  }
  void operator()(const Eigen::Vector3d& v) { Doubles(v.data(), 3); }
  void operator()(const Pose& X) {
    Doubles(X.R.data(), 9);
    Doubles(X.p.data(), 3);
  }
  void operator()(const ModuleVector& v) {
    (*this)(static_cast<int>(v.size()));
    Doubles(v.data(), static_cast<int>(v.size()));
  }
  // any other matrix: its shape, then its elements in storage order
  template <int R, int C, int O, int MR, int MC>
  void operator()(const Eigen::Matrix<double, R, C, O, MR, MC>& m) {
    (*this)(static_cast<int>(m.rows())), (*this)(static_cast<int>(m.cols()));
    Doubles(m.data(), static_cast<int>(m.size()));
  }
  void operator()(const std::string& s) {
    (*this)(static_cast<int>(s.size()));
    bytes.insert(bytes.end(), s.begin(), s.end());
  }
  template <typename T>
  void operator()(const std::vector<T>& v) {
    Sequence(v);
  }
  void operator()(const SharedPoints& v) { Sequence(v); }
  void operator()(const Chain& c) {
    (*this)(c.joints());
    for (int i = 0; i < c.joints(); ++i) (*this)(c.axis(i)), (*this)(c.link(i)), (*this)(c.lower(i)), (*this)(c.upper(i));
  }
  void operator()(const Backbone& b) { (*this)(b.points()), (*this)(b.tangents()), (*this)(b.arcs()); }
  std::vector<std::uint8_t> bytes;

 private:
  // its size, then its elements
  template <typename S>
  void Sequence(const S& v) {
    (*this)(static_cast<int>(v.size()));
    for (const auto& x : v) (*this)(x);
  }
  template <typename T>
  void Raw(const T& v) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof(T));
  }
  void Doubles(const double* d, int n) {
    for (int i = 0; i < n; ++i) Raw(d[i]);
  }
};

class Reader {
 public:
  explicit Reader(const std::vector<std::uint8_t>& b) : b_(b) {}
  template <typename T>
  void operator()(T& v) {
    if constexpr (std::is_enum_v<T>) {
      v = static_cast<T>(Raw<std::int32_t>());
    } else if constexpr (std::is_same_v<T, bool>) {
      v = Raw<std::uint8_t>() != 0;
    } else if constexpr (std::is_integral_v<T>) {
      const std::int64_t x = Raw<std::int64_t>();
      bool in_range = x >= 0;  // (an unsigned value of 64 bits travels as its signed bits' value)
      if constexpr (std::is_signed_v<T>)
        in_range = x >= std::numeric_limits<T>::min() && x <= std::numeric_limits<T>::max();
      else if constexpr (sizeof(T) < sizeof(std::int64_t))
        in_range = in_range && x <= static_cast<std::int64_t>(std::numeric_limits<T>::max());
      if (!in_range) throw std::invalid_argument("module message: an integer out of range");
      v = static_cast<T>(x);
    } else if constexpr (std::is_floating_point_v<T>) {
      v = Raw<double>();
    } else {
      Fields(*this, v);
    }
  }
  void operator()(Eigen::Vector3d& v) { Doubles(v.data(), 3); }
  void operator()(Pose& X) {
    Doubles(X.R.data(), 9);
    Doubles(X.p.data(), 3);
  }
  void operator()(ModuleVector& v) {
    v.resize(Count(kMaxModuleJoints));
    Doubles(v.data(), static_cast<int>(v.size()));
  }
  template <int R, int C, int O, int MR, int MC>
  void operator()(Eigen::Matrix<double, R, C, O, MR, MC>& m) {
    const int rows = Count(MR == Eigen::Dynamic ? kMaxItems : MR), cols = Count(MC == Eigen::Dynamic ? kMaxItems : MC);
    if ((R != Eigen::Dynamic && rows != R) || (C != Eigen::Dynamic && cols != C) ||
        static_cast<long>(rows) * cols > kMaxItems)
      throw std::invalid_argument("module message: a matrix of the wrong shape");
    m.resize(rows, cols);
    Doubles(m.data(), rows * cols);
  }
  void operator()(std::string& s) {
    const int n = Count(1 << 20);
    if (at_ + n > b_.size()) throw std::invalid_argument("module message: truncated");
    s.assign(b_.begin() + at_, b_.begin() + at_ + n);
    at_ += n;
  }
  template <typename T>
  void operator()(std::vector<T>& v) {
    v.resize(Count(kMaxItems));
    for (T& x : v) (*this)(x);
  }
  void operator()(Chain& c) {
    const int n = Count(kMaxModuleJoints);
    std::vector<Eigen::Vector3d> axes(n);
    std::vector<Pose> links(n);
    std::vector<double> lower(n), upper(n);
    for (int i = 0; i < n; ++i) (*this)(axes[i]), (*this)(links[i]), (*this)(lower[i]), (*this)(upper[i]);
    c = n > 0 ? Chain::FromParts(std::move(axes), std::move(links), std::move(lower), std::move(upper)) : Chain();
  }
  void operator()(Backbone& b) {
    std::vector<Eigen::Vector3d> points, tangents;
    std::vector<double> arcs;
    (*this)(points), (*this)(tangents), (*this)(arcs);
    b = points.empty() ? Backbone() : Backbone::FromParts(std::move(points), std::move(tangents), std::move(arcs));
  }
  void Tag(std::uint32_t tag) {
    if (Raw<std::uint32_t>() != tag) throw std::invalid_argument("module message: not the expected kind of value");
  }
  void End() const {
    if (at_ != b_.size()) throw std::invalid_argument("module message: trailing bytes");
  }

 private:
  template <typename T>
  T Raw() {
    if (at_ + sizeof(T) > b_.size()) throw std::invalid_argument("module message: truncated");
    T v;
    std::memcpy(&v, b_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  int Count(int max) {
    const auto n = Raw<std::int64_t>();
    if (n < 0 || n > max) throw std::invalid_argument("module message: bad count " + std::to_string(n));
    return static_cast<int>(n);
  }
  void Doubles(double* d, int n) {
    for (int i = 0; i < n; ++i) d[i] = Raw<double>();
  }
  const std::vector<std::uint8_t>& b_;
  size_t at_ = 0;
};

template <typename T>
std::vector<std::uint8_t> EncodeTagged(std::uint32_t tag, const T& value) {
  Writer w;
  w(static_cast<std::int64_t>(tag));
  w(value);
  return std::move(w.bytes);
}

template <typename T>
T DecodeTagged(std::uint32_t tag, const std::vector<std::uint8_t>& bytes) {
  Reader r(bytes);
  std::int64_t t = 0;
  r(t);
  if (t != tag) throw std::invalid_argument("module message: not the expected kind of value");
  T value;
  r(value);
  r.End();
  return value;
}

}  // namespace

namespace wholebody {

std::vector<std::uint8_t> Encode(const ShootingSetup& setup) { return EncodeTagged(kSetupTag, setup); }
std::vector<std::uint8_t> Encode(const ShootingCall& call) { return EncodeTagged(kCallTag, call); }
std::vector<std::uint8_t> Encode(const ShootingReply& reply) { return EncodeTagged(kReplyTag, reply); }

ShootingSetup DecodeSetup(const std::vector<std::uint8_t>& bytes) {
  ShootingSetup s = DecodeTagged<ShootingSetup>(kSetupTag, bytes);
  for (size_t j = 0; j < s.tasks.size(); ++j) {
    const ShootingTask& t = s.tasks[j];
    if (t.index != static_cast<int>(j) || t.active < 1 || t.active > t.chain.joints())
      throw std::invalid_argument("module message: a whole-body task out of order or of no joints");
  }
  if (s.curve.size() < 2) throw std::invalid_argument("module message: a curve of fewer than 2 points");
  return s;
}

ShootingCall DecodeCall(const std::vector<std::uint8_t>& bytes) {
  ShootingCall c = DecodeTagged<ShootingCall>(kCallTag, bytes);
  if (static_cast<int>(c.kind) < 0 || c.kind > ShootingKind::kPlaceTip) throw std::invalid_argument("module message: bad call");
  c.fit.Check();
  return c;
}

ShootingReply DecodeReply(const std::vector<std::uint8_t>& bytes) { return DecodeTagged<ShootingReply>(kReplyTag, bytes); }

}  // namespace wholebody

std::vector<std::uint8_t> Encode(const ModuleTask& task) { return EncodeTagged(kTaskTag, task); }
std::vector<std::uint8_t> Encode(const Survey& survey) { return EncodeTagged(kSurveyTag, survey); }
std::vector<std::uint8_t> Encode(const ModuleSolution& solution) { return EncodeTagged(kSolutionTag, solution); }

ModuleTask DecodeTask(const std::vector<std::uint8_t>& bytes) {
  ModuleTask t = DecodeTagged<ModuleTask>(kTaskTag, bytes);
  if (static_cast<int>(t.kind) < 0 || t.kind > ModuleKind::kUncontrolled)
    throw std::invalid_argument("module message: bad module kind");
  for (const std::vector<EndFrame>* v : {&t.starts, &t.ends})
    for (const EndFrame& e : *v)
      if (e.index < 0 || e.index >= t.stretch.size()) throw std::invalid_argument("module message: frame off the stretch");
  if (t.start_fits.size() > t.starts.size()) throw std::invalid_argument("module message: more fits than starts");
  for (const ModuleVector& f : t.start_fits)
    if (f.size() != 0 && f.size() != t.chain.joints()) throw std::invalid_argument("module message: a fit of the wrong size");
  t.settings.fit.Check();
  t.settings.wln.Check();
  t.settings.refine.Check();
  return t;
}

Survey DecodeSurvey(const std::vector<std::uint8_t>& bytes) { return DecodeTagged<Survey>(kSurveyTag, bytes); }

ModuleSolution DecodeSolution(const std::vector<std::uint8_t>& bytes) {
  ModuleSolution s = DecodeTagged<ModuleSolution>(kSolutionTag, bytes);
  if (static_cast<int>(s.status) < 0 || s.status > SolveStatus::kFailed) throw std::invalid_argument("module message: bad status");
  return s;
}

}  // namespace hyperfit
