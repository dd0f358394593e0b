#include "hyperfit/scheme/task.h"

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
      if (x < std::numeric_limits<T>::min() || x > std::numeric_limits<T>::max())
        throw std::invalid_argument("module message: an integer out of range");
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
