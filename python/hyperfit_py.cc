// `import hyperfit`: the scheme, `hyperfit solve` and `hyperfit run` from Python (pybind11).
//
// Everything goes through the code the CLI runs (src/app/commands.cc, src/io/scenario.cc):
// Scheme's settings are read by the scenario loader itself (from a scenario written for them),
// checked against the model by LoadProblemModel, a curve by LoadProblemCurve; solve_scenario
// is SolveJson, the JSON `hyperfit solve` prints; run_scenario is RunCommand (`hyperfit run`).
// Bad input raises ValueError with the CLI's one-line message; the GIL is released while C++
// works.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "app/commands.h"
#include "hyperfit/control/controller.h"
#include "hyperfit/sim/control_loop.h"
#include "hyperfit/io/report.h"
#include "hyperfit/io/scenario.h"
#include "hyperfit/scheme/scheme.h"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace {

// where the Scheme's own messages say they come from (a scenario file's path in the CLI's)
const char* const kSchemeWhere = "hyperfit.Scheme";

// the CLI's one-line form of a message (src/app/main.cc)
std::string OneLine(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

[[noreturn]] void Bad(const std::string& message) { throw hyperfit::BadInput(message); }

std::string TypeName(py::handle v) { return py::str(py::type::handle_of(v).attr("__name__")); }

// ---- JSON to Python ------------------------------------------------------------------------

py::object ToPy(const hyperfit::Json& j) {
  switch (j.type()) {
    case hyperfit::Json::value_t::object: {
      py::dict d;
      for (auto it = j.begin(); it != j.end(); ++it) d[py::str(it.key())] = ToPy(it.value());
      return std::move(d);
    }
    case hyperfit::Json::value_t::array: {
      py::list l;
      for (const hyperfit::Json& e : j) l.append(ToPy(e));
      return std::move(l);
    }
    case hyperfit::Json::value_t::string: return py::str(j.get_ref<const std::string&>());
    case hyperfit::Json::value_t::boolean: return py::bool_(j.get<bool>());
    case hyperfit::Json::value_t::number_integer: return py::int_(j.get<long long>());
    case hyperfit::Json::value_t::number_unsigned: return py::int_(j.get<unsigned long long>());
    case hyperfit::Json::value_t::number_float: return py::float_(j.get<double>());
    default: return py::none();
  }
}

// ---- arguments -----------------------------------------------------------------------------

// a path: str, bytes or os.PathLike
std::string PathArg(py::handle v, const std::string& what) {
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  if (py::isinstance<py::bytes>(v)) return v.cast<std::string>();
  if (py::hasattr(v, "__fspath__")) return PathArg(py::module_::import("os").attr("fspath")(v), what);
  Bad(what + ": expected a path (str or os.PathLike), got " + TypeName(v));
}

// an integer option (bool is not one)
int IntArg(py::handle v, const std::string& key) {
  if (PyBool_Check(v.ptr()) || !PyIndex_Check(v.ptr()))
    Bad(key + ": expected an integer, got " + TypeName(v));
  const py::object i = py::reinterpret_steal<py::object>(PyNumber_Index(v.ptr()));
  if (!i) throw py::error_already_set();
  int overflow = 0;
  const long long x = PyLong_AsLongLongAndOverflow(i.ptr(), &overflow);
  if (overflow || x < -1000000000LL || x > 1000000000LL) Bad(key + ": " + std::string(py::str(i)) + " out of range");
  return static_cast<int>(x);
}

std::string StrArg(py::handle v, const std::string& key) {
  if (!py::isinstance<py::str>(v)) Bad(key + ": expected a string, got " + TypeName(v));
  return v.cast<std::string>();
}

// numbers as float64 (any array-like of ints or floats; nothing else converted)
py::array_t<double> FloatArray(py::handle v, const std::string& key) {
  py::module_ np = py::module_::import("numpy");
  py::object a;
  try {
    a = np.attr("asarray")(v);
  } catch (const py::error_already_set& e) {
    Bad(key + ": not an array of numbers (" + std::string(e.what()) + ")");
  }
  const std::string kind = py::str(a.attr("dtype").attr("kind"));
  if (kind != "f" && kind != "i" && kind != "u")
    Bad(key + ": expected numbers, got an array of dtype " + std::string(py::str(a.attr("dtype"))));
  return py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a.attr("astype")("float64"));
}

std::vector<double> Numbers(py::handle v, const std::string& key, size_t n, double limit) {
  const py::array_t<double> a = FloatArray(v, key);
  if (a.ndim() != 1 || static_cast<size_t>(a.size()) != n)
    Bad(key + ": expected " + std::to_string(n) + " numbers");
  std::vector<double> out(a.data(), a.data() + n);
  for (double x : out)
    if (!std::isfinite(x) || std::abs(x) > limit) {
      std::ostringstream o;
      o << key << ": values must be finite and within " << limit;
      Bad(o.str());
    }
  return out;
}

// the curve: an (N, 3) array of finite numbers, N >= 2, two distinct points at least
std::vector<Eigen::Vector3d> PointsArg(py::handle v) {
  const py::array_t<double> a = FloatArray(v, "points");
  std::ostringstream shape;
  shape << "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) shape << (d ? ", " : "") << a.shape(d);
  shape << (a.ndim() == 1 ? ",)" : ")");
  if (a.ndim() != 2 || a.shape(1) != 3 || a.shape(0) < 2)
    Bad("points: expected an (N, 3) array with N >= 2, got shape " + shape.str());
  std::vector<Eigen::Vector3d> pts(static_cast<size_t>(a.shape(0)));
  const auto r = a.unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    pts[i] = Eigen::Vector3d(r(i, 0), r(i, 1), r(i, 2));
    if (!pts[i].allFinite()) Bad("points: row " + std::to_string(i) + " is not finite");
  }
  bool distinct = false;
  for (const Eigen::Vector3d& q : pts) distinct = distinct || (q - pts.front()).norm() > 1e-12;
  if (!distinct) Bad("points: fewer than two distinct points");
  return pts;
}

// base: None (aligned with the curve's start tangent), {"pos": .., "quat": ..} or (pos, quat)
std::optional<hyperfit::Pose> BaseArg(py::handle v) {
  if (v.is_none()) return std::nullopt;
  py::object pos, quat;
  if (py::isinstance<py::dict>(v)) {
    const py::dict d = py::reinterpret_borrow<py::dict>(v);
    for (auto kv : d) {
      const std::string k = py::str(kv.first);
      if (k != "pos" && k != "quat") Bad("base." + k + ": unknown key (expected one of: pos, quat)");
    }
    if (!d.contains("pos") || !d.contains("quat")) Bad("base: expected both pos and quat (w, x, y, z)");
    pos = d["pos"];
    quat = d["quat"];
  } else if (py::isinstance<py::tuple>(v) || py::isinstance<py::list>(v)) {
    const py::sequence s = py::reinterpret_borrow<py::sequence>(v);
    if (s.size() != 2) Bad("base: expected (pos, quat) or {'pos': .., 'quat': ..}");
    pos = s[0];
    quat = s[1];
  } else {
    Bad("base: expected None, (pos, quat) or {'pos': .., 'quat': ..}, got " + TypeName(v));
  }
  const std::vector<double> p = Numbers(pos, "base.pos", 3, 1e6);
  const std::vector<double> q = Numbers(quat, "base.quat", 4, 1e6);
  if (std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]) < 1e-9)
    Bad("base.quat: zero quaternion");
  return hyperfit::Pose::FromPosQuat(p.data(), q.data());
}

// ---- Scheme settings through the scenario loader --------------------------------------------

// a YAML double-quoted string
std::string Quoted(const std::string& s) {
  std::string o = "\"";
  for (unsigned char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += static_cast<char>(c);
    } else if (c < 0x20 || c == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", c);
      o += buf;
    } else {
      o += static_cast<char>(c);
    }
  }
  return o + "\"";
}

// a Python value as YAML flow text: what the same value in a scenario file would be
void EmitYaml(std::ostringstream& o, py::handle v, const std::string& key, int depth = 0) {
  if (depth > 32) Bad(key + ": nested more than 32 levels deep");
  const py::module_ np = py::module_::import("numpy");
  if (v.is_none()) {
    o << "null";
  } else if (PyBool_Check(v.ptr())) {
    o << (v.ptr() == Py_True ? "true" : "false");
  } else if (PyLong_Check(v.ptr())) {
    o << std::string(py::str(v));
  } else if (PyFloat_Check(v.ptr())) {
    const double x = PyFloat_AsDouble(v.ptr());
    if (std::isnan(x)) {
      o << ".nan";
    } else if (std::isinf(x)) {
      o << (x > 0 ? ".inf" : "-.inf");
    } else {
      char buf[40];
      std::snprintf(buf, sizeof buf, "%.17g", x);
      o << buf;
    }
  } else if (py::isinstance<py::str>(v)) {
    o << Quoted(v.cast<std::string>());
  } else if (py::isinstance(v, np.attr("generic")) || py::isinstance(v, np.attr("ndarray"))) {
    EmitYaml(o, v.attr("tolist")(), key, depth + 1);  // numpy scalars and arrays: their Python values
  } else if (py::isinstance<py::dict>(v)) {
    o << "{";
    bool first = true;
    for (auto kv : py::reinterpret_borrow<py::dict>(v)) {
      if (!py::isinstance<py::str>(kv.first)) Bad(key + ": a key must be a plain name, got " + TypeName(kv.first));
      const std::string k = kv.first.cast<std::string>();
      o << (first ? "" : ", ") << Quoted(k) << ": ";
      EmitYaml(o, kv.second, key + "." + k, depth + 1);
      first = false;
    }
    o << "}";
  } else if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
    o << "[";
    size_t i = 0;
    for (py::handle e : py::reinterpret_borrow<py::sequence>(v)) {
      o << (i ? ", " : "");
      EmitYaml(o, e, key + "[" + std::to_string(i++) + "]", depth + 1);
    }
    o << "]";
  } else {
    Bad(key + ": unsupported value of type " + TypeName(v));
  }
}

// a temporary file, removed when done
struct TempFile {
  std::string path;
  explicit TempFile(const std::string& text) {
    std::error_code ec;
    fs::path dir = fs::temp_directory_path(ec);
    if (ec) dir = "/tmp";
    std::string name = (dir / "hyperfit-scheme-XXXXXX.yaml").string();
    std::vector<char> buf(name.begin(), name.end());
    buf.push_back('\0');
    const int fd = ::mkstemps(buf.data(), 5);
    if (fd < 0) throw std::runtime_error(name + ": cannot write a temporary file: " + std::strerror(errno));
    path = buf.data();
    const bool ok = ::write(fd, text.data(), text.size()) == static_cast<ssize_t>(text.size());
    ::close(fd);
    if (!ok) throw std::runtime_error(path + ": cannot write a temporary file");
  }
  ~TempFile() {
    std::error_code ec;
    fs::remove(path, ec);
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
};

// "<file>[:<line>]: rest" -> "<where>: rest"
std::string Reword(const std::string& message, const std::string& file, const std::string& where) {
  if (message.rfind(file, 0) != 0) return message;
  size_t i = file.size();
  if (i < message.size() && message[i] == ':') {
    size_t j = i + 1;
    while (j < message.size() && std::isdigit(static_cast<unsigned char>(message[j]))) ++j;
    if (j > i + 1 && j < message.size() && message[j] == ':') i = j;
  }
  return where + message.substr(i);
}

// ---- the objects ---------------------------------------------------------------------------

// What a solve returns: the keys of `hyperfit solve`'s JSON, q as a NumPy array.
struct Result {
  py::dict report;
  py::object q;
};

Result MakeResult(const hyperfit::Json& j) {
  using namespace py::literals;
  Result r;
  r.report = py::reinterpret_borrow<py::dict>(ToPy(j));
  r.q = py::module_::import("numpy").attr("array")(r.report["q"], "dtype"_a = "float64");
  return r;
}

// a solve's overrides, as `hyperfit solve`'s options (bound: solve only)
hyperfit::Overrides OverridesArg(const py::kwargs& kw, bool solve) {
  hyperfit::Overrides o;
  for (auto kv : kw) {
    const std::string k = py::str(kv.first);
    const py::handle v = kv.second;
    if (v.is_none()) continue;  // None: the scenario's
    if (k == "method") {
      o.method = StrArg(v, "--method");
      if (o.method.empty()) Bad("--method: empty");
    } else if (k == "junctions") {
      o.junctions = StrArg(v, "--junctions");
      if (o.junctions.empty()) Bad("--junctions: '' is not one of paper, candidates");
    } else if (k == "k") {
      o.has_k = true;
      o.k = IntArg(v, "--k");
    } else if (k == "threads") {
      o.has_threads = true;
      o.threads = IntArg(v, "--threads");
    } else if (k == "shifts") {
      o.shifts = IntArg(v, "--shifts");
      if (o.shifts < 0 || o.shifts > 20) Bad("--shifts: " + std::to_string(o.shifts) + " out of range [0, 20]");
    } else if (k == "rolls") {
      o.rolls = IntArg(v, "--rolls");
      if (o.rolls < 1 || o.rolls > 72) Bad("--rolls: " + std::to_string(o.rolls) + " out of range [1, 72]");
    } else if (k == "tip") {
      o.tip = Numbers(v, "--tip", 3, 1e6);
    } else if (k == "bound" && solve) {
      o.bound = IntArg(v, "--bound");
      if (o.bound < 0 || o.bound > 100000) Bad("--bound: " + std::to_string(o.bound) + " out of range [0, 100000]");
    } else {
      Bad(std::string(solve ? "solve_scenario" : "run_scenario") + ": unknown option '" + k +
          "' (expected one of: " + (solve ? "bound, " : "") + "junctions, k, method, rolls, shifts, threads, tip)");
    }
  }
  return o;
}

// hyperfit.Scheme: a model and the scheme's settings, solving curves given as arrays
class PyScheme {
 public:
  PyScheme(py::handle model_path, const py::kwargs& settings) {
    model_path_ = PathArg(model_path, "model_path");
    if (model_path_.empty()) Bad("model_path: empty path");
    // the settings as a scenario's `scheme` block: the loader's own parse and messages
    std::ostringstream y;
    std::error_code ec;
    const std::string model_abs = fs::absolute(model_path_, ec).string();
    y << "model: " << Quoted(ec ? model_path_ : model_abs) << "\n";
    y << "curve: {type: bezier, control_points: [[0, 0, 0], [1, 0, 0]]}\n";
    if (py::len(settings) > 0) {
      y << "scheme: ";
      EmitYaml(y, settings, "scheme");
      y << "\n";
    }
    const std::string text = y.str();
    if (text.size() > (1u << 20)) Bad(std::string(kSchemeWhere) + ": scheme: settings larger than 1 MiB");
    py::gil_scoped_release release;
    hyperfit::Problem p;
    {
      const TempFile file(text);
      try {
        p.scenario = hyperfit::LoadScenario(file.path);
      } catch (const hyperfit::ScenarioError& e) {
        Bad(Reword(e.what(), file.path, kSchemeWhere));
      }
    }
    p.scenario.path = kSchemeWhere;
    p.scenario.name = fs::path(model_path_).stem().string();
    p.scenario.model = model_path_;
    hyperfit::LoadProblemModel(&p);
    scenario_ = std::move(p.scenario);
    model_ = std::move(p.model);
    chain_ = std::move(p.chain);
    // a first scheme for the usual case (the base aligned with the curve): construction errors now
    free_[1].push_back(std::make_unique<hyperfit::Scheme>(chain_, ParamsFor(true)));
  }

  Result Solve(py::handle points, py::handle base, py::handle spacing) {
    std::vector<Eigen::Vector3d> pts = PointsArg(points);
    const std::optional<hyperfit::Pose> X = BaseArg(base);
    double sp = hyperfit::CurveSpec().spacing;
    if (!spacing.is_none()) {
      if (PyBool_Check(spacing.ptr()) || !(PyFloat_Check(spacing.ptr()) || PyIndex_Check(spacing.ptr())))
        Bad("spacing: expected a number, got " + TypeName(spacing));
      sp = py::float_(py::reinterpret_borrow<py::object>(spacing)).cast<double>();
      if (!(sp > 0 && sp <= 10)) {
        std::ostringstream o;
        o << "spacing: value " << sp << " out of range (0, 10]";
        Bad(o.str());
      }
    }
    hyperfit::Json j;
    {
      py::gil_scoped_release release;
      hyperfit::Problem p;
      p.scenario = scenario_;
      p.scenario.curve = hyperfit::CurveSpec();
      p.scenario.curve.type = "polyline";
      p.scenario.curve.points = std::move(pts);
      p.scenario.curve.spacing = sp;
      p.curve = hyperfit::LoadProblemCurve(p.scenario, chain_);
      const bool roll = !X.has_value() && scenario_.scheme.base_roll;
      p.base = X ? *X : hyperfit::BuildBase(p.scenario, p.curve, chain_.model_base());
      p.scenario.scheme.base_roll = roll;
      Lease lease(this, roll);
      const hyperfit::SchemeResult r = hyperfit::SolveProblem(p, lease.scheme.get());
      j["model"] = scenario_.model;
      j["k"] = scenario_.scheme.fit.k;
      j["threads"] = scenario_.scheme.threads;
      j.update(hyperfit::SolveReport(r, chain_));
    }
    return MakeResult(j);
  }

  const std::string& model_path() const { return model_path_; }
  const hyperfit::Chain& chain() const { return chain_; }
  const hyperfit::SchemeParams& params() const { return scenario_.scheme; }

 private:
  // a scheme of this object's, owned by one solve at a time (Python threads solve side by side)
  struct Lease {
    PyScheme* owner;
    bool roll;
    std::unique_ptr<hyperfit::Scheme> scheme;
    Lease(PyScheme* o, bool r) : owner(o), roll(r) {
      {
        std::lock_guard<std::mutex> lock(owner->mutex_);
        std::vector<std::unique_ptr<hyperfit::Scheme>>& f = owner->free_[roll];
        if (!f.empty()) {
          scheme = std::move(f.back());
          f.pop_back();
        }
      }
      if (!scheme) scheme = std::make_unique<hyperfit::Scheme>(owner->chain_, owner->ParamsFor(roll));
    }
    ~Lease() {
      std::lock_guard<std::mutex> lock(owner->mutex_);
      owner->free_[roll].push_back(std::move(scheme));
    }
    Lease(const Lease&) = delete;
    Lease& operator=(const Lease&) = delete;
  };

  hyperfit::SchemeParams ParamsFor(bool roll) const {
    hyperfit::SchemeParams s = scenario_.scheme;
    s.base_roll = roll;
    return s;
  }

  std::string model_path_;
  hyperfit::Scenario scenario_;
  hyperfit::MjModelPtr model_;
  hyperfit::Chain chain_;
  std::mutex mutex_;
  std::vector<std::unique_ptr<hyperfit::Scheme>> free_[2];
};

py::dict SettingsDict(const hyperfit::SchemeParams& p) {
  using namespace py::literals;
  return py::dict("method"_a = hyperfit::ToString(p.method), "module_joints"_a = p.module_joints, "epsilon"_a = p.epsilon,
                  "k"_a = p.fit.k, "commit"_a = p.fit.commit,
                  "grid"_a = py::dict("min_deg"_a = p.fit.q_min / hyperfit::kDeg, "max_deg"_a = p.fit.q_max / hyperfit::kDeg,
                                      "step_deg"_a = p.fit.step / hyperfit::kDeg),
                  "threads"_a = p.threads,
                  "candidates"_a = py::dict("shifts"_a = p.candidates.shifts, "rolls"_a = p.candidates.rolls),
                  "refine"_a = py::dict("iterations"_a = p.refine.iterations, "starts"_a = p.refine.starts),
                  "wln"_a = py::dict("iterations"_a = p.wln.max_iterations, "tol"_a = p.wln.tol_pos));
}

Result SolveScenario(py::handle path, const py::kwargs& kw) {
  const std::string scenario = PathArg(path, "path");
  const hyperfit::Overrides o = OverridesArg(kw, true);
  hyperfit::Json j;
  {
    py::gil_scoped_release release;
    j = hyperfit::SolveJson(scenario, o);
  }
  return MakeResult(j);
}

py::tuple RunScenarioPy(py::handle path, py::handle out, bool render, const py::kwargs& kw) {
  const std::string scenario = PathArg(path, "path");
  const std::string out_arg = out.is_none() ? std::string() : PathArg(out, "out");
  const hyperfit::Overrides o = OverridesArg(kw, false);
  std::string out_dir = out_arg;
  int rc = hyperfit::kExitOk;
  {
    py::gil_scoped_release release;
    if (out_dir.empty()) {
      // the CLI's default folder, renders/<scenario name>
      try {
        out_dir = "renders/" + hyperfit::LoadScenario(scenario).name;
      } catch (const hyperfit::ScenarioError& e) {
        Bad(e.what());
      }
    }
    // `hyperfit run` itself (src/app/run_command.cc): it prints the CLI's status line
    rc = hyperfit::RunCommand(scenario, o, out_dir, render);
  }
  const fs::path dir = fs::absolute(out_dir).lexically_normal();
  const std::string summary_path = (dir / "summary.json").string();
  hyperfit::Json summary;
  {
    std::ifstream f(summary_path);
    if (!f) throw std::runtime_error(summary_path + ": the run wrote no summary");
    summary = hyperfit::Json::parse(f, nullptr, false);
    if (summary.is_discarded()) throw std::runtime_error(summary_path + ": not JSON");
  }
  if (rc != hyperfit::kExitOk) {
    const std::string why = summary.contains("divergence") && summary["divergence"].is_string()
                                ? summary["divergence"].get<std::string>()
                                : std::string("exit code ") + std::to_string(rc);
    if (PyErr_WarnEx(PyExc_RuntimeWarning, ("hyperfit: the run failed: " + why).c_str(), 1) != 0)
      throw py::error_already_set();
  }
  return py::make_tuple(ToPy(summary), (dir / "log.csv").string());
}

// points as an (N, 3) array
py::array_t<double> Rows(const hyperfit::SharedPoints& v) {
  py::array_t<double> a({static_cast<py::ssize_t>(v.size()), static_cast<py::ssize_t>(3)});
  auto w = a.mutable_unchecked<2>();
  for (py::ssize_t i = 0; i < static_cast<py::ssize_t>(v.size()); ++i)
    for (int k = 0; k < 3; ++k) w(i, k) = v[static_cast<int>(i)](k);
  return a;
}

py::array_t<double> Vector(const std::vector<double>& v) {
  py::array_t<double> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}

// hyperfit.Controller: a moving scenario's controller (hyperfit::Controller), ticked by the
// caller with the curve at each tick
class PyController {
 public:
  explicit PyController(py::handle path) {
    const std::string scenario = PathArg(path, "path");
    py::gil_scoped_release release;
    problem_ = hyperfit::LoadProblem(scenario, hyperfit::Overrides());
    const hyperfit::Scenario& s = problem_.scenario;
    if (s.motion.type.empty()) Bad(s.path + ": curve.motion: a Controller needs a moving scenario");
    if (s.motion.type == "tip_path") Bad(s.path + ": curve.motion.type: tip_path moves a tip, not a curve");
    motion_ = hyperfit::StartMotion(&problem_);
    scheme_ = std::make_unique<hyperfit::Scheme>(problem_.chain, s.scheme);
    const hyperfit::SchemeResult first = hyperfit::SolveProblem(problem_, scheme_.get());
    base0_ = first.base;
    insertion0_ = motion_->Insertion(0);
    controller_ = std::make_unique<hyperfit::Controller>(
        scheme_.get(), hyperfit::ControllerOf(s.control, problem_.model.get(), problem_.chain), first);
  }

  // the scenario's curve at time t: its points and exact tangents
  py::tuple Curve(double t) const {
    hyperfit::Motion::Sample s;
    {
      py::gil_scoped_release release;
      s = motion_->At(t);
    }
    return py::make_tuple(Rows(s.curve.points()), Rows(s.curve.tangents()));
  }

  py::tuple Tick(py::handle points, double t, py::handle tangents, py::handle base) {
    if (!std::isfinite(t) || t < 0) Bad("t: expected a finite time >= 0");
    std::vector<Eigen::Vector3d> pts = PointsArg(points);
    std::vector<Eigen::Vector3d> tan;
    if (!tangents.is_none()) {
      tan = PointsArg(tangents);
      if (tan.size() != pts.size()) Bad("tangents: expected one per point");
    }
    const std::optional<hyperfit::Pose> X = BaseArg(base);
    hyperfit::ControlStep step;
    {
      py::gil_scoped_release release;
      hyperfit::Backbone curve = MakeCurve(std::move(pts), std::move(tan));
      // the bolted base slid by the scenario's insertion since t = 0 unless given
      const hyperfit::Pose X_WB = X ? *X : hyperfit::SlidBase(base0_, motion_->Insertion(t) - insertion0_);
      step = controller_->Tick(curve, X_WB);
    }
    return py::make_tuple(Vector(step.q), Vector(step.qdot));
  }

  const hyperfit::Controller& controller() const { return *controller_; }
  const hyperfit::Problem& problem() const { return problem_; }

 private:
  static hyperfit::Backbone MakeCurve(std::vector<Eigen::Vector3d> pts, std::vector<Eigen::Vector3d> tan) {
    try {
      hyperfit::Backbone b = hyperfit::Backbone::FromPoints(std::move(pts));
      if (tan.empty()) return b;
      return hyperfit::Backbone::FromParts(std::vector<Eigen::Vector3d>(b.points()), std::move(tan), b.arcs());
    } catch (const std::invalid_argument& e) {
      Bad(std::string("points: ") + e.what());
    }
  }

  hyperfit::Problem problem_;
  std::unique_ptr<hyperfit::Motion> motion_;
  std::unique_ptr<hyperfit::Scheme> scheme_;
  std::unique_ptr<hyperfit::Controller> controller_;
  hyperfit::Pose base0_;
  double insertion0_ = 0;
};

// bad input: ValueError with the CLI's message (other failures stay RuntimeError)
void BindErrors() {
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const hyperfit::BadInput& e) {
      PyErr_SetString(PyExc_ValueError, OneLine(e.what()).c_str());
    } catch (const hyperfit::ScenarioError& e) {
      PyErr_SetString(PyExc_ValueError, OneLine(e.what()).c_str());
    } catch (const std::invalid_argument& e) {
      PyErr_SetString(PyExc_ValueError, OneLine(e.what()).c_str());
    }
  });
}

// hyperfit.Result: a solve's report
void BindResult(py::module_& m) {
  using namespace py::literals;
  py::class_<Result>(m, "Result",
                     "A solve's report: the keys of `hyperfit solve`'s JSON as attributes (q as a float64 "
                     "array), e.g. q, base, modules, shape, tip_error, all_constraints_met, load, time.")
      .def_property_readonly("q", [](const Result& r) { return r.q; }, "joint angles (rad, MJCF joint order)")
      .def("__getattr__",
           [](const Result& r, const std::string& k) -> py::object {
             if (r.report.contains(k)) return r.report[py::str(k)];
             throw py::attribute_error("'hyperfit.Result' has no attribute '" + k + "'");
           })
      .def("__getitem__",
           [](const Result& r, const std::string& k) -> py::object {
             if (k == "q") return r.q;
             if (r.report.contains(k)) return r.report[py::str(k)];
             throw py::key_error(k);
           })
      .def("__contains__", [](const Result& r, const std::string& k) { return r.report.contains(k); })
      .def("keys", [](const Result& r) { return py::list(r.report.attr("keys")()); })
      .def("__dir__",
           [](const Result& r) {
             py::list l(r.report.attr("keys")());
             for (const char* k : {"keys", "to_dict"}) l.append(k);
             return l;
           })
      .def("to_dict", [](const Result& r) { return py::module_::import("copy").attr("deepcopy")(r.report); },
           "the report as `hyperfit solve` prints it (q a list)")
      .def("__repr__", [](const Result& r) {
        std::ostringstream o;
        o << "<hyperfit.Result method=" << std::string(py::str(r.report["method"]))
          << " all_constraints_met=" << (r.report["all_constraints_met"].cast<bool>() ? "True" : "False")
          << " shape.rms=" << r.report["shape"]["rms"].cast<double>() << " tip_error=" << r.report["tip_error"].cast<double>()
          << ">";
        return o.str();
      });
}

// hyperfit.Scheme: a model and the scheme's settings
void BindScheme(py::module_& m) {
  using namespace py::literals;
  py::class_<PyScheme>(m, "Scheme",
                       "Scheme(model_path, **settings): the scheme for an MJCF model. settings are a scenario's "
                       "`scheme` keys (method, module_joints, epsilon, k, commit, grid={min_deg, max_deg, step_deg}, "
                       "threads, candidates={shifts, rolls}, refine={iterations, starts}, wln={iterations, tol}), "
                       "checked as the scenario loader checks them.")
      .def(py::init([](py::handle model_path, const py::kwargs& settings) {
             return std::make_unique<PyScheme>(model_path, settings);
           }),
           "model_path"_a)
      .def("solve", &PyScheme::Solve, "points"_a, "base"_a = py::none(), "spacing"_a = py::none(),
           "Fits the joints to the curve through `points` ((N, 3), world), resampled at `spacing` (default 0.02, "
           "a polyline scenario's). base: None (at the first point, x along the start tangent, the roll the main "
           "controller's, as `base: {align: tangent}`), or {'pos': [x, y, z], 'quat': [w, x, y, z]} / (pos, quat) "
           "for the root body. Returns a Result.")
      .def_property_readonly("model_path", &PyScheme::model_path)
      .def_property_readonly("joints", [](const PyScheme& s) { return s.chain().joints(); })
      .def_property_readonly("joint_names",
                             [](const PyScheme& s) {
                               py::list l;
                               for (int i = 0; i < s.chain().joints(); ++i) l.append(s.chain().joint_name(i));
                               return l;
                             })
      .def_property_readonly("modules", [](const PyScheme& s) { return s.chain().joints() / s.params().module_joints; })
      .def_property_readonly("settings", [](const PyScheme& s) { return SettingsDict(s.params()); },
                             "the effective settings (every scenario `scheme` key)")
      .def("__repr__", [](const PyScheme& s) {
        return "<hyperfit.Scheme model='" + s.model_path() + "' joints=" + std::to_string(s.chain().joints()) +
               " method=" + hyperfit::ToString(s.params().method) + " k=" + std::to_string(s.params().fit.k) + ">";
      });
}

// hyperfit.Controller: a moving scenario's real-time controller
void BindController(py::module_& m) {
  using namespace py::literals;
  py::class_<PyController>(m, "Controller",
                           "Controller(path): the real-time controller of a moving scenario (its model, scheme and "
                           "control settings), started from the cold solve of its curve at t = 0. Each tick is bounded "
                           "work; cold solves run on the controller's planner thread.")
      .def(py::init([](py::handle path) { return std::make_unique<PyController>(path); }), "path"_a)
      .def("tick", &PyController::Tick, "points"_a, "t"_a, "tangents"_a = py::none(), "base"_a = py::none(),
           "One tick on the desired curve at time t: points (N, 3), world, from the base on (used as given, not "
           "resampled); tangents (N, 3) exact unit tangents, default central differences; base None (the "
           "scenario's base, slid by its insertion at t) or (pos, quat). Returns (targets, rates): joint targets "
           "(rad) and their rates (rad/s), chain order, within the joint speed limit. The GIL is released.")
      .def("curve", &PyController::Curve, "t"_a,
           "The scenario's desired curve at time t: (points, tangents), (N, 3) each.")
      .def_property_readonly("period", [](const PyController& c) { return c.controller().params().period; })
      .def_property_readonly("speed_limit", [](const PyController& c) { return c.controller().params().speed_limit; })
      .def_property_readonly("replan_ticks", [](const PyController& c) { return c.controller().params().replan_ticks; })
      .def_property_readonly("ticks", [](const PyController& c) { return c.controller().ticks(); })
      .def_property_readonly("plans", [](const PyController& c) { return c.controller().plans(); })
      .def_property_readonly("joints", [](const PyController& c) { return c.problem().chain.joints(); })
      .def_property_readonly("targets", [](const PyController& c) { return Vector(c.controller().step().q); },
                             "the last tick's joint targets (rad); before the first tick, the cold solve's");
}

// solve_scenario and run_scenario: the CLI's solve and run
void BindRuns(py::module_& m) {
  using namespace py::literals;
  m.def("solve_scenario", &SolveScenario, "path"_a,
        "`hyperfit solve PATH`: overrides method, k, threads, junctions, shifts, rolls, tip=(x, y, z), bound as the "
        "CLI's options. Returns a Result with the keys of its JSON.");
  m.def("run_scenario", &RunScenarioPy, "path"_a, "out"_a = py::none(), "render"_a = false,
        "`hyperfit run PATH [--out OUT] [--no-render]` (overrides as solve_scenario's but bound): simulates the "
        "scenario and writes log.csv, summary.json and timing.json (the wall times, not in the summary) (and, "
        "rendering, the pictures) to out (default renders/<scenario>), printing the CLI's status line. Returns "
        "(summary dict, path of log.csv); a diverged run warns (RuntimeWarning).");
}

}  // namespace

PYBIND11_MODULE(hyperfit, m) {
  m.doc() =
      "hyperfit: the modular control scheme for hyper-redundant robots (MuJoCo).\n\n"
      "Scheme(model_path, **settings).solve(points, base=None) fits the model's joints to a curve;\n"
      "solve_scenario(path, **overrides) is `hyperfit solve`, run_scenario(path, out, render) is\n"
      "`hyperfit run`. Bad input raises ValueError with the CLI's one-line message.";
  m.attr("__version__") = HYPERFIT_VERSION;

  BindErrors();
  BindResult(m);
  BindScheme(m);
  BindController(m);
  BindRuns(m);
}
