#include "scheme/task.h"

#include <time.h>

#include <cstring>
#include <stdexcept>
#include <type_traits>

namespace hf {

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

class Writer {
 public:
  template <typename T>
  void Raw(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* p = reinterpret_cast<const std::uint8_t*>(&v);
    bytes.insert(bytes.end(), p, p + sizeof(T));
  }
  void Vec3(const Eigen::Vector3d& v) { Doubles(v.data(), 3); }
  void Pose_(const Pose& X) {
    Doubles(X.R.data(), 9);
    Vec3(X.p);
  }
  void Doubles(const double* d, int n) {
    for (int i = 0; i < n; ++i) Raw(d[i]);
  }
  void Module(const ModuleVector& v) {
    Raw(static_cast<std::int32_t>(v.size()));
    Doubles(v.data(), static_cast<int>(v.size()));
  }
  void String(const std::string& s) {
    Raw(static_cast<std::int32_t>(s.size()));
    bytes.insert(bytes.end(), s.begin(), s.end());
  }
  template <typename T, typename F>
  void List(const std::vector<T>& v, F each) {
    Raw(static_cast<std::int32_t>(v.size()));
    for (const T& x : v) each(x);
  }
  void Load_(const Load& l) {
    Raw(l.cpu_seconds);
    Raw(static_cast<std::int64_t>(l.evaluations));
  }
  std::vector<std::uint8_t> bytes;
};

class Reader {
 public:
  explicit Reader(const std::vector<std::uint8_t>& b) : b_(b) {}
  template <typename T>
  T Raw() {
    static_assert(std::is_trivially_copyable_v<T>);
    if (at_ + sizeof(T) > b_.size()) throw std::invalid_argument("module message: truncated");
    T v;
    std::memcpy(&v, b_.data() + at_, sizeof(T));
    at_ += sizeof(T);
    return v;
  }
  int Count(int max) {
    const auto n = Raw<std::int32_t>();
    if (n < 0 || n > max) throw std::invalid_argument("module message: bad count " + std::to_string(n));
    return n;
  }
  Eigen::Vector3d Vec3() {
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v(i) = Raw<double>();
    return v;
  }
  Pose Pose_() {
    Pose X;
    for (int i = 0; i < 9; ++i) X.R.data()[i] = Raw<double>();
    X.p = Vec3();
    return X;
  }
  ModuleVector Module() {
    ModuleVector v(Count(kMaxModuleJoints));
    for (int i = 0; i < v.size(); ++i) v(i) = Raw<double>();
    return v;
  }
  std::string String() {
    const int n = Count(1 << 20);
    if (at_ + n > b_.size()) throw std::invalid_argument("module message: truncated");
    std::string s(b_.begin() + at_, b_.begin() + at_ + n);
    at_ += n;
    return s;
  }
  Load Load_() {
    Load l;
    l.cpu_seconds = Raw<double>();
    l.evaluations = Raw<std::int64_t>();
    return l;
  }
  void Tag(std::uint32_t tag) {
    if (Raw<std::uint32_t>() != tag) throw std::invalid_argument("module message: not the expected kind of value");
  }
  void End() const {
    if (at_ != b_.size()) throw std::invalid_argument("module message: trailing bytes");
  }

 private:
  const std::vector<std::uint8_t>& b_;
  size_t at_ = 0;
};

constexpr int kMaxItems = 1 << 24;  // a sanity bound on any list in a message

}  // namespace

std::vector<std::uint8_t> Encode(const ModuleTask& t) {
  Writer w;
  w.Raw(kTaskTag);
  w.Raw(static_cast<std::int32_t>(t.index));
  w.Raw(static_cast<std::int32_t>(t.kind));
  // the chain: axes, links, limits
  const int n = t.chain.joints();
  w.Raw(static_cast<std::int32_t>(n));
  for (int i = 0; i < n; ++i) {
    w.Vec3(t.chain.axis(i));
    w.Pose_(t.chain.link(i));
    w.Raw(t.chain.lower(i));
    w.Raw(t.chain.upper(i));
  }
  // the stretch: points, tangents, arc lengths
  w.Raw(static_cast<std::int32_t>(t.stretch.size()));
  for (int i = 0; i < t.stretch.size(); ++i) {
    w.Vec3(t.stretch.point(i));
    w.Vec3(t.stretch.tangent(i));
    w.Raw(t.stretch.arc(i));
  }
  auto end_frame = [&](const EndFrame& e) {
    w.Raw(static_cast<std::int32_t>(e.index));
    w.Pose_(e.frame);
  };
  w.List(t.starts, end_frame);
  w.List(t.ends, end_frame);
  const ModuleSettings& s = t.settings;
  w.Raw(static_cast<std::int32_t>(s.fit.k));
  w.Raw(static_cast<std::int32_t>(s.fit.commit));
  w.Raw(s.fit.q_min);
  w.Raw(s.fit.q_max);
  w.Raw(s.fit.step);
  w.Raw(static_cast<std::uint8_t>(s.fit.prune));
  w.Raw(static_cast<std::uint8_t>(s.wln.bounded));
  w.Raw(static_cast<std::uint8_t>(s.wln.weighted));
  w.Raw(static_cast<std::int32_t>(s.wln.max_iterations));
  w.Raw(s.wln.tol_pos);
  w.Raw(s.wln.tol_rot);
  w.Raw(static_cast<std::int32_t>(s.wln.give_up_iteration));
  w.Raw(s.wln.give_up_error);
  w.Raw(static_cast<std::int32_t>(s.refine.iterations));
  w.Raw(static_cast<std::int32_t>(s.refine.starts));
  w.Raw(static_cast<std::uint8_t>(s.fit_stage));
  w.Raw(static_cast<std::uint8_t>(s.wln_stage));
  w.Raw(static_cast<std::uint8_t>(s.refine_stage));
  w.Raw(static_cast<std::uint8_t>(s.free_end_roll));
  w.Module(t.q_fit);
  w.Module(t.q_seed);
  w.Raw(static_cast<std::uint8_t>(t.inject_fault));
  return std::move(w.bytes);
}

ModuleTask DecodeTask(const std::vector<std::uint8_t>& bytes) {
  Reader r(bytes);
  r.Tag(kTaskTag);
  ModuleTask t;
  t.index = r.Raw<std::int32_t>();
  const int kind = r.Raw<std::int32_t>();
  if (kind < 0 || kind > static_cast<int>(ModuleKind::kUncontrolled))
    throw std::invalid_argument("module message: bad module kind");
  t.kind = static_cast<ModuleKind>(kind);
  const int n = r.Count(kMaxModuleJoints);
  std::vector<Eigen::Vector3d> axes(n);
  std::vector<Pose> links(n);
  std::vector<double> lower(n), upper(n);
  for (int i = 0; i < n; ++i) {
    axes[i] = r.Vec3();
    links[i] = r.Pose_();
    lower[i] = r.Raw<double>();
    upper[i] = r.Raw<double>();
  }
  if (n > 0) t.chain = Chain::FromParts(std::move(axes), std::move(links), std::move(lower), std::move(upper));
  const int np = r.Count(kMaxItems);
  if (np > 0) {
    std::vector<Eigen::Vector3d> points(np), tangents(np);
    std::vector<double> arc(np);
    for (int i = 0; i < np; ++i) {
      points[i] = r.Vec3();
      tangents[i] = r.Vec3();
      arc[i] = r.Raw<double>();
    }
    t.stretch = Backbone::FromParts(std::move(points), std::move(tangents), std::move(arc));
  }
  auto frames = [&](std::vector<EndFrame>* v) {
    v->resize(r.Count(kMaxItems));
    for (EndFrame& e : *v) {
      e.index = r.Raw<std::int32_t>();
      e.frame = r.Pose_();
      if (e.index < 0 || e.index >= t.stretch.size()) throw std::invalid_argument("module message: frame off the stretch");
    }
  };
  frames(&t.starts);
  frames(&t.ends);
  ModuleSettings& s = t.settings;
  s.fit.k = r.Raw<std::int32_t>();
  s.fit.commit = r.Raw<std::int32_t>();
  s.fit.q_min = r.Raw<double>();
  s.fit.q_max = r.Raw<double>();
  s.fit.step = r.Raw<double>();
  s.fit.prune = r.Raw<std::uint8_t>() != 0;
  s.wln.bounded = r.Raw<std::uint8_t>() != 0;
  s.wln.weighted = r.Raw<std::uint8_t>() != 0;
  s.wln.max_iterations = r.Raw<std::int32_t>();
  s.wln.tol_pos = r.Raw<double>();
  s.wln.tol_rot = r.Raw<double>();
  s.wln.give_up_iteration = r.Raw<std::int32_t>();
  s.wln.give_up_error = r.Raw<double>();
  s.refine.iterations = r.Raw<std::int32_t>();
  s.refine.starts = r.Raw<std::int32_t>();
  s.fit_stage = r.Raw<std::uint8_t>() != 0;
  s.wln_stage = r.Raw<std::uint8_t>() != 0;
  s.refine_stage = r.Raw<std::uint8_t>() != 0;
  s.free_end_roll = r.Raw<std::uint8_t>() != 0;
  s.fit.Check();
  s.wln.Check();
  s.refine.Check();
  t.q_fit = r.Module();
  t.q_seed = r.Module();
  t.inject_fault = r.Raw<std::uint8_t>() != 0;
  r.End();
  return t;
}

std::vector<std::uint8_t> Encode(const Survey& s) {
  Writer w;
  w.Raw(kSurveyTag);
  w.Raw(static_cast<std::int32_t>(s.index));
  w.List(s.fits, [&](const ModuleVector& q) { w.Module(q); });
  w.List(s.edges, [&](const Edge& e) {
    w.Raw(static_cast<std::int32_t>(e.start));
    w.Raw(static_cast<std::int32_t>(e.end));
    w.Raw(e.cost);
    w.Module(e.q);
    w.Pose_(e.reached);
  });
  w.Raw(static_cast<std::int32_t>(s.tests));
  w.Load_(s.load);
  return std::move(w.bytes);
}

Survey DecodeSurvey(const std::vector<std::uint8_t>& bytes) {
  Reader r(bytes);
  r.Tag(kSurveyTag);
  Survey s;
  s.index = r.Raw<std::int32_t>();
  s.fits.resize(r.Count(kMaxItems));
  for (ModuleVector& q : s.fits) q = r.Module();
  s.edges.resize(r.Count(kMaxItems));
  for (Edge& e : s.edges) {
    e.start = r.Raw<std::int32_t>();
    e.end = r.Raw<std::int32_t>();
    e.cost = r.Raw<double>();
    e.q = r.Module();
    e.reached = r.Pose_();
  }
  s.tests = r.Raw<std::int32_t>();
  s.load = r.Load_();
  r.End();
  return s;
}

std::vector<std::uint8_t> Encode(const ModuleSolution& s) {
  Writer w;
  w.Raw(kSolutionTag);
  w.Raw(static_cast<std::int32_t>(s.index));
  w.Module(s.q_fit);
  w.Module(s.q);
  w.Raw(static_cast<std::int32_t>(s.status));
  w.Raw(s.fit_cost);
  w.Raw(static_cast<std::int32_t>(s.wln_iterations));
  w.Raw(static_cast<std::int32_t>(s.refine_iterations));
  w.Raw(static_cast<std::int32_t>(s.starts));
  w.Raw(s.shape_cost_fit);
  w.Raw(s.shape_cost);
  w.Raw(s.pos_error);
  w.Raw(s.rot_error);
  w.Raw(static_cast<std::uint8_t>(s.repaired));
  w.String(s.message);
  w.Load_(s.load);
  return std::move(w.bytes);
}

ModuleSolution DecodeSolution(const std::vector<std::uint8_t>& bytes) {
  Reader r(bytes);
  r.Tag(kSolutionTag);
  ModuleSolution s;
  s.index = r.Raw<std::int32_t>();
  s.q_fit = r.Module();
  s.q = r.Module();
  const int status = r.Raw<std::int32_t>();
  if (status < 0 || status > static_cast<int>(SolveStatus::kFailed))
    throw std::invalid_argument("module message: bad status");
  s.status = static_cast<SolveStatus>(status);
  s.fit_cost = r.Raw<double>();
  s.wln_iterations = r.Raw<std::int32_t>();
  s.refine_iterations = r.Raw<std::int32_t>();
  s.starts = r.Raw<std::int32_t>();
  s.shape_cost_fit = r.Raw<double>();
  s.shape_cost = r.Raw<double>();
  s.pos_error = r.Raw<double>();
  s.rot_error = r.Raw<double>();
  s.repaired = r.Raw<std::uint8_t>() != 0;
  s.message = r.String();
  s.load = r.Load_();
  r.End();
  return s;
}

}  // namespace hf
