#include "hyperfit/io/scenario.h"

#include <cctype>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/yaml.h>

namespace hyperfit {
namespace {

namespace fs = std::filesystem;

constexpr double kMaxCoordinate = 1e6;       // model units; far beyond any robot here
constexpr size_t kMaxControlPoints = 64;     // de Casteljau is quadratic in the degree
constexpr size_t kMaxPolylinePoints = 1000000;
constexpr long kMaxCurvePoints = 2000000;    // resampled points (length / spacing)
constexpr std::uintmax_t kMaxScenarioBytes = 1 << 20;
constexpr double kSameStart = 1e-6;          // model units: a morph's two curves start at one point

// a message on one line of at most 400 characters (values quoted in it may hold anything)
std::string OneLine(std::string m) {
  for (char& c : m)
    if (static_cast<unsigned char>(c) < 0x20) c = ' ';
  if (m.size() > 400) m = m.substr(0, 397) + "...";
  return m;
}

// "" if `path` is a readable regular file, else what is wrong with it
std::string FileProblem(const std::string& path) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (!fs::exists(st)) return "does not exist";
  if (fs::is_directory(st)) return "is a folder, not a file";
  if (!fs::is_regular_file(st)) return "is not a regular file";
  std::ifstream probe(path);
  if (!probe) return "cannot be read (permission denied?)";
  return "";
}

// one scenario being read: the file name for messages
struct Reader {
  std::string file;

  [[noreturn]] void Fail(const YAML::Node& node, const std::string& key, const std::string& what) const {
    std::ostringstream o;
    o << file;
    const YAML::Mark mark = node.Mark();
    if (mark.line >= 0) o << ":" << mark.line + 1;
    o << ": " << key << ": " << what;
    throw ScenarioError(OneLine(o.str()));
  }

  void Keys(const YAML::Node& map, const std::string& where, const std::set<std::string>& allowed) const {
    if (!map.IsMap()) Fail(map, where.empty() ? "(top level)" : where, "expected a mapping of keys");
    std::set<std::string> seen;
    for (const auto& kv : map) {
      if (!kv.first.IsScalar()) Fail(kv.first, where.empty() ? "(top level)" : where, "a key must be a plain name");
      const std::string k = kv.first.Scalar();
      // yaml-cpp keeps the first of two equal keys: a repeated key is almost always a typo
      if (!seen.insert(k).second)
        Fail(kv.first, where.empty() ? k : where + "." + k, "key given twice");
      if (!allowed.count(k)) {
        std::string list;
        for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
        Fail(kv.first, where.empty() ? k : where + "." + k, "unknown key (expected one of: " + list + ")");
      }
    }
  }

  double Number(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) Fail(n, key, "expected a number");
    const std::string text = n.Scalar();
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (text.empty() || end == text.c_str() || *end != '\0') {
      // YAML spellings of special values
      if (text == ".nan" || text == ".NaN" || text == ".NAN" || text == ".inf" || text == ".Inf" || text == "-.inf" ||
          text == "-.Inf")
        Fail(n, key, "value '" + text + "' is not finite");
      Fail(n, key, "'" + text + "' is not a number");
    }
    if (!std::isfinite(v)) Fail(n, key, "value '" + text + "' is not finite");
    return v;
  }

  double Range(const YAML::Node& n, const std::string& key, double lo, double hi, bool lo_open = false) const {
    const double v = Number(n, key);
    if (v < lo || v > hi || (lo_open && v == lo)) {
      std::ostringstream o;
      o << "value " << v << " out of range " << (lo_open ? "(" : "[") << lo << ", " << hi << "]";
      Fail(n, key, o.str());
    }
    return v;
  }

  int Int(const YAML::Node& n, const std::string& key, int lo, int hi) const {
    const double v = Number(n, key);
    if (v != std::floor(v)) Fail(n, key, "expected an integer, got '" + n.Scalar() + "'");
    if (v < lo || v > hi)
      Fail(n, key, "value " + n.Scalar() + " out of range [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(v);
  }

  // an integer whose range its settings' Check() gives (here: only what an int holds)
  int Integer(const YAML::Node& n, const std::string& key) const {
    constexpr int kMost = std::numeric_limits<int>::max();
    if (std::abs(Number(n, key)) > kMost) Fail(n, key, "value " + n.Scalar() + " is too large for an integer");
    return Int(n, key, -kMost, kMost);
  }

  bool Bool(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) Fail(n, key, "expected true or false");
    const std::string t = n.Scalar();
    if (t == "true" || t == "True" || t == "yes" || t == "on") return true;
    if (t == "false" || t == "False" || t == "no" || t == "off") return false;
    Fail(n, key, "expected true or false, got '" + t + "'");
  }

  std::string String(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) Fail(n, key, "expected a string");
    return n.Scalar();
  }

  // a point or direction: three finite numbers of at most kMaxCoordinate in magnitude
  Eigen::Vector3d Vec3(const YAML::Node& n, const std::string& key) const {
    if (!n.IsSequence() || n.size() != 3) Fail(n, key, "expected a list of 3 numbers [x, y, z]");
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i)
      v[i] = Range(n[i], key + "[" + std::to_string(i) + "]", -kMaxCoordinate, kMaxCoordinate);
    return v;
  }

  std::string Choice(const YAML::Node& n, const std::string& key, const std::vector<std::string>& options) const {
    const std::string v = String(n, key);
    for (const auto& o : options)
      if (v == o) return v;
    std::string list;
    for (const auto& o : options) list += (list.empty() ? "" : ", ") + o;
    Fail(n, key, "'" + v + "' is not one of: " + list);
  }
};

std::string Resolve(const std::string& scenario, const std::string& rel) {
  if (rel.empty() || fs::path(rel).is_absolute()) return rel;
  std::string p = (fs::path(scenario).parent_path() / rel).lexically_normal().string();
  if (p.size() > 1 && p.back() == '/') p.pop_back();  // "dir/." is "dir"
  return p;
}

// the [x, y, z] points of the list at `key`, at most `most` of them
std::vector<Eigen::Vector3d> ReadPoints(const Reader& rd, const YAML::Node& p, const std::string& key, size_t most) {
  if (!p.IsSequence()) rd.Fail(p, key, "expected a list of [x, y, z] points");
  if (p.size() > most) rd.Fail(p, key, std::to_string(p.size()) + " points, more than " + std::to_string(most));
  std::vector<Eigen::Vector3d> points;
  for (size_t i = 0; i < p.size(); ++i) points.push_back(rd.Vec3(p[i], key + "[" + std::to_string(i) + "]"));
  return points;
}

// true if two of the points differ
bool Distinct(const std::vector<Eigen::Vector3d>& points) {
  for (const Eigen::Vector3d& q : points)
    if ((q - points.front()).norm() > 1e-12) return true;
  return false;
}

// a Bezier curve's or a polyline's points under `key`.`name`: at least two, two distinct
void ReadCurvePoints(const Reader& rd, const YAML::Node& c, const std::string& key, const char* name, CurveSpec* spec) {
  const std::string k = key + "." + name;
  const bool bezier = spec->type == "bezier";
  spec->points = ReadPoints(rd, c[name], k, bezier ? kMaxControlPoints : kMaxPolylinePoints);
  if (spec->points.size() < 2)
    rd.Fail(c[name], k, bezier ? "a Bezier curve needs at least 2 control points" : "a polyline needs at least 2 points");
  if (!Distinct(spec->points)) rd.Fail(c[name], k, "fewer than two distinct points");
}

// a polyline's points, given in the scenario or in a CSV file (`path`: the scenario)
void ReadPolyline(const Reader& rd, const YAML::Node& c, const std::string& key, const std::string& path,
                  CurveSpec* spec) {
  if (c["points"]) ReadCurvePoints(rd, c, key, "points", spec);
  if (c["file"]) spec->file = Resolve(path, rd.String(c["file"], key + ".file"));
  if (c["points"].IsDefined() == !spec->file.empty()) rd.Fail(c, key, "a polyline needs exactly one of 'points' or 'file'");
  if (!spec->file.empty())
    if (const std::string problem = FileProblem(spec->file); !problem.empty())
      rd.Fail(c["file"], key + ".file", "file '" + spec->file + "' " + problem);
}

// a curve spec under `key` ("curve", or "curve.motion.to" for a morph's target)
CurveSpec ReadCurve(const Reader& rd, const YAML::Node& c, const std::string& key, const std::string& path,
                    double spacing, bool with_motion) {
  CurveSpec spec;
  spec.spacing = spacing;
  std::set<std::string> keys = {"type", "control_points", "points", "file", "radius", "pitch", "turns", "center", "spacing"};
  if (with_motion) keys.insert("motion");
  rd.Keys(c, key, keys);
  if (!c["type"]) rd.Fail(c, key + ".type", "missing (bezier, polyline or helix)");
  spec.type = rd.Choice(c["type"], key + ".type", {"bezier", "polyline", "helix"});
  if (c["spacing"]) spec.spacing = rd.Range(c["spacing"], key + ".spacing", 0.0, 10.0, true);
  if (spec.type == "bezier") {
    if (!c["control_points"]) rd.Fail(c, key + ".control_points", "missing");
    ReadCurvePoints(rd, c, key, "control_points", &spec);
  } else if (spec.type == "polyline") {
    ReadPolyline(rd, c, key, path, &spec);
  } else {
    if (c["radius"]) spec.radius = rd.Range(c["radius"], key + ".radius", 0.0, 1e6, true);
    if (c["pitch"]) spec.pitch = rd.Range(c["pitch"], key + ".pitch", -1e6, 1e6);
    if (c["turns"]) spec.turns = rd.Range(c["turns"], key + ".turns", 0.0, 1e3, true);
    if (c["center"]) spec.center = rd.Vec3(c["center"], key + ".center");
  }
  return spec;
}

std::string Point(const Eigen::Vector3d& v) {
  std::ostringstream o;
  o << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return o.str();
}

// the first point of a curve spec; a CSV file's error keeps its own "<file>:<line>:" form
Eigen::Vector3d StartOf(const Reader& rd, const YAML::Node& node, const std::string& key, const CurveSpec& c) {
  try {
    return CurveStart(c);
  } catch (const std::exception& e) {
    const std::string what = e.what();
    if (!c.file.empty() && what.rfind(c.file, 0) == 0) throw ScenarioError(OneLine(what));
    rd.Fail(node, key, what);
  }
}

constexpr const char* kMotionKey = "curve.motion";

// curve.motion's setting `name`, which its type needs
YAML::Node Needed(const Reader& rd, const YAML::Node& m, const std::string& type, const char* name) {
  if (!m[name]) rd.Fail(m, std::string(kMotionKey) + "." + name, "missing (curve.motion type " + type + " needs it)");
  return m[name];
}

// follow_the_leader: the speed and travel of the lead-in along the curve
void ReadLeader(const Reader& rd, const YAML::Node& m, const CurveSpec& curve, MotionSpec* mo) {
  const std::string mk = kMotionKey;
  mo->speed = rd.Range(Needed(rd, m, mo->type, "speed"), mk + ".speed", 0.0, 1e3, true);
  mo->travel = rd.Range(Needed(rd, m, mo->type, "travel"), mk + ".travel", 0.0, 1e6, true);
  if (m["profile"]) mo->profile = rd.Choice(m["profile"], mk + ".profile", {"constant", "minimum_jerk"});
  const double points = mo->travel / curve.spacing;
  if (!(points <= kMaxCurvePoints))
    rd.Fail(m["travel"], mk + ".travel",
            "would give about " + std::to_string(static_cast<long long>(points)) +
                " lead-in points at curve.spacing (more than " + std::to_string(kMaxCurvePoints) + ")");
}

// serpenoid: the wave, resolved by the curve's points
void ReadSerpenoid(const Reader& rd, const YAML::Node& m, const CurveSpec& curve, MotionSpec* mo) {
  const std::string mk = kMotionKey;
  mo->amplitude = rd.Range(Needed(rd, m, mo->type, "amplitude"), mk + ".amplitude", 0.0, 10.0);
  mo->wavelength = rd.Range(Needed(rd, m, mo->type, "wavelength"), mk + ".wavelength", 0.0, 1e6, true);
  mo->frequency_hz = rd.Range(Needed(rd, m, mo->type, "frequency_hz"), mk + ".frequency_hz", 0.0, 100.0, true);
  if (m["spatial"]) mo->spatial = rd.Bool(m["spatial"], mk + ".spatial");
  for (const char* name : {"pitch_amplitude", "pitch_phase_deg"})
    if (m[name] && !mo->spatial) rd.Fail(m[name], mk + "." + name, "only with spatial: true");
  if (mo->spatial) {
    mo->pitch_amplitude = rd.Range(Needed(rd, m, mo->type, "pitch_amplitude"), mk + ".pitch_amplitude", 0.0, 10.0);
    if (m["pitch_phase_deg"])
      mo->pitch_phase = rd.Range(m["pitch_phase_deg"], mk + ".pitch_phase_deg", -360, 360) * kDeg;
  }
  // the turn between two points: the wave must stay resolved by the curve's points
  const double curvature = std::hypot(mo->amplitude, mo->pitch_amplitude);
  const double turn = curvature * curve.spacing;
  if (turn > Motion::kMaxWaveTurn) {
    std::ostringstream o;
    o << "curvature " << curvature << " at curve.spacing " << curve.spacing << " turns by " << turn
      << " rad per point (more than " << Motion::kMaxWaveTurn << "): lower it or curve.spacing";
    rd.Fail(m["amplitude"], mk + ".amplitude", o.str());
  }
}

// morph: the target curve, starting where the curve starts, and the morph's duration
void ReadMorph(const Reader& rd, const YAML::Node& m, const std::string& path, const CurveSpec& curve,
               MotionSpec* mo) {
  const std::string mk = kMotionKey;
  mo->to = ReadCurve(rd, Needed(rd, m, mo->type, "to"), mk + ".to", path, curve.spacing, false);
  mo->duration = rd.Range(Needed(rd, m, mo->type, "duration"), mk + ".duration", 0.0, 3600, true);
  const Eigen::Vector3d a = StartOf(rd, m, "curve", curve), b = StartOf(rd, m["to"], mk + ".to", mo->to);
  if ((a - b).norm() > kSameStart)
    rd.Fail(m["to"], mk + ".to",
            "starts at " + Point(b) + ", not at the curve's first point " + Point(a) + ": a morph keeps the start");
}

// tip_path: the tip's Bezier path and its duration
void ReadTipPath(const Reader& rd, const YAML::Node& m, MotionSpec* mo) {
  const std::string k = std::string(kMotionKey) + ".control_points";
  const YAML::Node p = Needed(rd, m, mo->type, "control_points");
  mo->control_points = ReadPoints(rd, p, k, kMaxControlPoints);
  if (mo->control_points.size() < 2) rd.Fail(p, k, "a Bezier path needs at least 2 control points");
  if (!Distinct(mo->control_points))
    rd.Fail(p, k, "fewer than two distinct points (a fixed tip target is sim.tip_targets)");
  mo->duration = rd.Range(Needed(rd, m, mo->type, "duration"), std::string(kMotionKey) + ".duration", 0.0, 3600, true);
}

// curve.motion: the type and its settings (`curve`: the scenario's curve, already read)
MotionSpec ReadMotion(const Reader& rd, const YAML::Node& m, const std::string& path, const CurveSpec& curve) {
  const std::string mk = kMotionKey;
  MotionSpec mo;
  mo.spacing = curve.spacing;
  if (!m.IsMap()) rd.Fail(m, mk, "expected a mapping of keys (type and its settings)");
  if (!m["type"]) rd.Fail(m, mk + ".type", "missing (follow_the_leader, serpenoid, morph or tip_path)");
  mo.type = rd.Choice(m["type"], mk + ".type", {"follow_the_leader", "serpenoid", "morph", "tip_path"});
  if (mo.type == "follow_the_leader") {
    rd.Keys(m, mk, {"type", "speed", "travel", "profile"});
    ReadLeader(rd, m, curve, &mo);
  } else if (mo.type == "serpenoid") {
    rd.Keys(m, mk, {"type", "amplitude", "wavelength", "frequency_hz", "spatial", "pitch_amplitude", "pitch_phase_deg"});
    ReadSerpenoid(rd, m, curve, &mo);
  } else if (mo.type == "morph") {
    rd.Keys(m, mk, {"type", "to", "duration"});
    ReadMorph(rd, m, path, curve, &mo);
  } else {
    rd.Keys(m, mk, {"type", "control_points", "duration"});
    ReadTipPath(rd, m, &mo);
  }
  return mo;
}

// a YAML error as "<file>[:<line>]: <what>" on one line
ScenarioError YamlError(const std::string& path, const YAML::Mark& mark, const std::string& what) {
  std::ostringstream o;
  o << path;
  if (mark.line >= 0) o << ":" << mark.line + 1;
  o << ": " << what;
  return ScenarioError(OneLine(o.str()));
}

// the file's YAML document, not empty (a missing, huge or malformed file is a ScenarioError)
YAML::Node ParseFile(const std::string& path) {
  const std::string problem = FileProblem(path);
  if (!problem.empty()) throw ScenarioError(path + ": cannot open scenario file: " + problem);
  std::error_code ec;
  if (fs::file_size(path, ec) > kMaxScenarioBytes)
    throw ScenarioError(path + ": scenario file is larger than 1 MiB: not a scenario");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::DeepRecursion& e) {
    // yaml-cpp 0.7 gives this one the message "bad file"
    throw YamlError(path, e.mark, "YAML syntax error: nested more than " + std::to_string(e.depth()) + " levels deep");
  } catch (const YAML::Exception& e) {
    throw YamlError(path, e.mark, "YAML syntax error: " + e.msg);
  }
  if (!root || root.IsNull()) throw ScenarioError(path + ": scenario file is empty");
  return root;
}

// name, description and model (`s->path`: the scenario file)
void ReadHeader(const Reader& rd, const YAML::Node& root, Scenario* s) {
  s->name = fs::path(s->path).stem().string();
  if (root["name"]) {
    s->name = rd.String(root["name"], "name");
    // the name becomes a folder (renders/<name>): a plain file name, nothing that climbs out
    bool plain = !s->name.empty() && s->name != "." && s->name != ".." && s->name.size() <= 128;
    for (char ch : s->name)
      plain = plain && (std::isalnum(static_cast<unsigned char>(ch)) || ch == '_' || ch == '-' || ch == '.');
    if (!plain)
      rd.Fail(root["name"], "name", "'" + s->name + "' is not a plain name (letters, digits, '_', '-', '.'; at most 128)");
  }
  if (root["description"]) s->description = rd.String(root["description"], "description");
  if (!root["model"]) rd.Fail(root, "model", "missing (the MJCF scene or robot file)");
  s->model = Resolve(s->path, rd.String(root["model"], "model"));
  if (const std::string problem = FileProblem(s->model); !problem.empty())
    rd.Fail(root["model"], "model", "file '" + s->model + "' " + problem);
}

// The longest replan delay a scenario may ask for (ticks): ten seconds at 1 kHz.
constexpr int kMaxReplanTicks = 10000;

ControlSpec ReadControl(const Reader& rd, const YAML::Node& ctl) {
  ControlSpec c;
  rd.Keys(ctl, "control", {"rate_hz", "replan_ticks", "joint_speed_limit"});
  if (ctl["rate_hz"]) c.rate_hz = rd.Range(ctl["rate_hz"], "control.rate_hz", 0.0, 10000, true);
  if (ctl["replan_ticks"]) c.replan_ticks = rd.Int(ctl["replan_ticks"], "control.replan_ticks", 1, kMaxReplanTicks);
  if (ctl["joint_speed_limit"])
    c.joint_speed_limit = rd.Range(ctl["joint_speed_limit"], "control.joint_speed_limit", 0.0, 1000, true);
  return c;
}

// base (`motion`: curve.motion, already read)
BaseSpec ReadBase(const Reader& rd, const YAML::Node& b, const MotionSpec& motion) {
  BaseSpec base;
  rd.Keys(b, "base", {"align", "pos", "roll_deg"});
  if (b["align"]) base.align = rd.Choice(b["align"], "base.align", {"tangent", "x", "model"});
  if (b["pos"]) {
    base.has_pos = true;
    base.pos = rd.Vec3(b["pos"], "base.pos");
    if (motion.type == "follow_the_leader")
      rd.Fail(b["pos"], "base.pos", "not with curve.motion type follow_the_leader (the base starts at the lead-in's start)");
  }
  if (b["roll_deg"]) {
    base.roll_auto = b["roll_deg"].IsScalar() && b["roll_deg"].Scalar() == "auto";
    if (!base.roll_auto) base.roll = rd.Range(b["roll_deg"], "base.roll_deg", -180, 180) * kDeg;
  }
  return base;
}

// the node of a scheme key ("scheme.grid.step_deg") under `scheme`, or its nearest given parent
YAML::Node SchemeNode(const YAML::Node& scheme, const std::string& key) {
  YAML::Node node = scheme;
  size_t from = std::string("scheme.").size();
  while (from < key.size() && node.IsMap()) {
    const size_t dot = key.find('.', from);
    const std::string part = key.substr(from, dot == std::string::npos ? std::string::npos : dot - from);
    if (!node[part]) break;
    node = node[part];
    if (dot == std::string::npos) break;
    from = dot + 1;
  }
  return node;
}

// the grid, the candidates, the refinement and WLN blocks of `scheme`
void ReadSchemeStages(const Reader& rd, const YAML::Node& sc, SchemeParams* p) {
  if (const YAML::Node g = sc["grid"]) {
    rd.Keys(g, "scheme.grid", {"min_deg", "max_deg", "step_deg"});
    if (g["min_deg"]) p->fit.q_min = rd.Number(g["min_deg"], "scheme.grid.min_deg") * kDeg;
    if (g["max_deg"]) p->fit.q_max = rd.Number(g["max_deg"], "scheme.grid.max_deg") * kDeg;
    if (g["step_deg"]) p->fit.step = rd.Number(g["step_deg"], "scheme.grid.step_deg") * kDeg;
  }
  if (const YAML::Node c = sc["candidates"]) {
    rd.Keys(c, "scheme.candidates", {"shifts", "rolls"});
    if (c["shifts"]) p->candidates.shifts = rd.Integer(c["shifts"], "scheme.candidates.shifts");
    if (c["rolls"]) p->candidates.rolls = rd.Integer(c["rolls"], "scheme.candidates.rolls");
  }
  if (const YAML::Node r = sc["refine"]) {
    rd.Keys(r, "scheme.refine", {"iterations", "starts"});
    if (r["iterations"]) p->refine.iterations = rd.Integer(r["iterations"], "scheme.refine.iterations");
    if (r["starts"]) p->refine.starts = rd.Integer(r["starts"], "scheme.refine.starts");
  }
  if (const YAML::Node w = sc["wln"]) {
    rd.Keys(w, "scheme.wln", {"iterations", "tol"});
    if (w["iterations"]) p->wln.max_iterations = rd.Integer(w["iterations"], "scheme.wln.iterations");
    if (w["tol"]) p->wln.tol_pos = p->wln.tol_rot = rd.Number(w["tol"], "scheme.wln.tol");
  }
}

// scheme: the values as given, then SchemeParams::Check's ranges, reported at their key
SchemeParams ReadScheme(const Reader& rd, const YAML::Node& sc) {
  rd.Keys(sc, "scheme", {"method", "module_joints", "epsilon", "k", "commit", "grid", "threads", "candidates", "refine", "wln"});
  SchemeParams p;
  if (sc["method"]) {
    try {
      p.method = ParseMethod(rd.String(sc["method"], "scheme.method"));
    } catch (const std::invalid_argument& e) {
      rd.Fail(sc["method"], "scheme.method", e.what());
    }
  }
  if (sc["module_joints"]) p.module_joints = rd.Integer(sc["module_joints"], "scheme.module_joints");
  if (sc["epsilon"]) p.epsilon = rd.Number(sc["epsilon"], "scheme.epsilon");
  if (sc["k"]) p.fit.k = rd.Integer(sc["k"], "scheme.k");
  if (sc["commit"]) p.fit.commit = rd.Integer(sc["commit"], "scheme.commit");
  if (sc["threads"]) p.threads = rd.Integer(sc["threads"], "scheme.threads");
  ReadSchemeStages(rd, sc, &p);
  try {
    p.Check();
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    const size_t colon = what.find(": ");
    const std::string key = what.substr(0, colon);
    rd.Fail(SchemeNode(sc, key), key, colon == std::string::npos ? what : what.substr(colon + 2));
  }
  return p;
}

// a time-ordered list under `key` (sim.tip_targets, sim.faults) of {`shape`} entries with
// `keys`: each entry's time (required, in [0, 3600], not before the one before it), then the
// rest by `read_rest`
template <class T, class ReadRest>
std::vector<T> ReadTimed(const Reader& rd, const YAML::Node& list, const std::string& key, const std::string& shape,
                         const std::set<std::string>& keys, const std::string& entries, ReadRest read_rest) {
  if (!list.IsSequence()) rd.Fail(list, key, "expected a list of {" + shape + "}");
  std::vector<T> out;
  double last = 0;
  for (size_t i = 0; i < list.size(); ++i) {
    const std::string k = key + "[" + std::to_string(i) + "]";
    rd.Keys(list[i], k, keys);
    if (!list[i]["time"]) rd.Fail(list[i], k + ".time", "missing");
    T t;
    t.time = rd.Range(list[i]["time"], k + ".time", 0.0, 3600);
    read_rest(list[i], k, &t);
    if (t.time < last) rd.Fail(list[i]["time"], k + ".time", entries + " must be in time order");
    last = t.time;
    out.push_back(t);
  }
  return out;
}

std::vector<TipTarget> ReadTipTargets(const Reader& rd, const YAML::Node& tt) {
  return ReadTimed<TipTarget>(rd, tt, "sim.tip_targets", "time, pos[, approach]", {"time", "pos", "approach"}, "targets",
                              [&rd](const YAML::Node& n, const std::string& k, TipTarget* t) {
                                if (!n["pos"]) rd.Fail(n, k + ".pos", "missing");
                                t->pos = rd.Vec3(n["pos"], k + ".pos");
                                if (!n["approach"]) return;
                                t->has_approach = true;
                                t->approach = rd.Vec3(n["approach"], k + ".approach");
                                if (t->approach.norm() < 1e-9) rd.Fail(n["approach"], k + ".approach", "zero vector");
                              });
}

std::vector<FaultSpec> ReadFaults(const Reader& rd, const YAML::Node& fl) {
  return ReadTimed<FaultSpec>(rd, fl, "sim.faults", "time, kind, module", {"time", "kind", "module"}, "faults",
                              [&rd](const YAML::Node& n, const std::string& k, FaultSpec* f) {
                                if (n["kind"])
                                  f->kind = rd.Choice(n["kind"], k + ".kind", {"controller", "nan_ctrl", "nan_state"});
                                if (n["module"]) f->module = rd.Int(n["module"], k + ".module", 1, 1000);
                              });
}

// sim (`motion`: curve.motion, already read)
SimSpec ReadSim(const Reader& rd, const YAML::Node& sm, const MotionSpec& motion) {
  rd.Keys(sm, "sim", {"duration", "move_time", "gravity", "gravity_compensation", "log_every", "settle_tol", "tip_targets", "faults"});
  SimSpec m;
  if (sm["duration"]) m.duration = rd.Range(sm["duration"], "sim.duration", 0.0, 3600, true);
  if (sm["move_time"]) m.move_time = rd.Range(sm["move_time"], "sim.move_time", 0.0, 3600, true);
  if (sm["gravity"]) m.gravity = rd.Bool(sm["gravity"], "sim.gravity");
  if (sm["gravity_compensation"]) m.gravity_compensation = rd.Bool(sm["gravity_compensation"], "sim.gravity_compensation");
  if (sm["log_every"]) m.log_every = rd.Int(sm["log_every"], "sim.log_every", 1, 1000000);
  if (sm["settle_tol"]) m.settle_tol = rd.Range(sm["settle_tol"], "sim.settle_tol", 0.0, 100, true);
  if (sm["tip_targets"]) m.tip_targets = ReadTipTargets(rd, sm["tip_targets"]);
  if (sm["faults"]) m.faults = ReadFaults(rd, sm["faults"]);
  if (motion.type == "tip_path" && !m.tip_targets.empty())
    rd.Fail(sm["tip_targets"], "sim.tip_targets", "not with curve.motion type tip_path (the motion gives the tip target)");
  if (m.move_time > m.duration) rd.Fail(sm["move_time"] ? sm["move_time"] : sm, "sim.move_time", "longer than sim.duration");
  for (size_t i = 0; i < m.tip_targets.size(); ++i)
    if (m.tip_targets[i].time >= m.duration)
      rd.Fail(sm["tip_targets"][i]["time"], "sim.tip_targets[" + std::to_string(i) + "].time",
              "not before sim.duration: the move would never start");
  return m;
}

constexpr double kMaxFrames = 100000;  // PNG files of one run: far more than any video needs

// render (`sim`: the simulation settings, already read)
RenderSpec ReadRender(const Reader& rd, const YAML::Node& r, const SimSpec& sim) {
  rd.Keys(r, "render", {"width", "height", "fps", "camera", "lookat", "distance", "azimuth", "elevation", "video"});
  RenderSpec v;
  if (r["width"]) v.width = rd.Int(r["width"], "render.width", 16, 4096);
  if (r["height"]) v.height = rd.Int(r["height"], "render.height", 16, 4096);
  if (r["fps"]) v.fps = rd.Range(r["fps"], "render.fps", 0.0, 240, true);
  if (r["camera"]) v.camera = rd.String(r["camera"], "render.camera");
  if (r["lookat"]) v.lookat = rd.Vec3(r["lookat"], "render.lookat");
  if (r["distance"]) v.distance = rd.Range(r["distance"], "render.distance", 0.0, 1e5, true);
  if (r["azimuth"]) v.azimuth = rd.Range(r["azimuth"], "render.azimuth", -360, 360);
  if (r["elevation"]) v.elevation = rd.Range(r["elevation"], "render.elevation", -90, 90);
  if (r["video"]) v.video = rd.Bool(r["video"], "render.video");
  const double frames = v.fps * sim.duration;
  if (frames > kMaxFrames)
    rd.Fail(r["fps"] ? r["fps"] : r, "render.fps",
            "would write " + std::to_string(static_cast<long>(frames)) + " frames over sim.duration (more than 100000)");
  return v;
}

Scenario LoadFile(const std::string& path) {
  const Reader rd{path};
  const YAML::Node root = ParseFile(path);
  Scenario s;
  s.path = path;
  rd.Keys(root, "", {"name", "description", "model", "curve", "base", "scheme", "sim", "render", "control"});
  ReadHeader(rd, root, &s);
  if (!root["curve"]) rd.Fail(root, "curve", "missing");
  s.curve = ReadCurve(rd, root["curve"], "curve", path, s.curve.spacing, true);
  if (const YAML::Node m = root["curve"]["motion"]) s.motion = ReadMotion(rd, m, path, s.curve);
  if (const YAML::Node c = root["control"]) s.control = ReadControl(rd, c);
  if (const YAML::Node b = root["base"]) s.base = ReadBase(rd, b, s.motion);
  if (const YAML::Node sc = root["scheme"]) s.scheme = ReadScheme(rd, sc);
  if (const YAML::Node sm = root["sim"]) s.sim = ReadSim(rd, sm, s.motion);
  if (const YAML::Node r = root["render"]) s.render = ReadRender(rd, r, s.sim);
  if (!s.motion.type.empty() && 1 / s.control.rate_hz > s.sim.duration)
    rd.Fail(root["control"] ? root["control"] : root, "control.rate_hz", "a control period of " + std::to_string(1 / s.control.rate_hz) +
                                                    " s is longer than sim.duration (" + std::to_string(s.sim.duration) + " s)");
  // the base roll is the main controller's choice only when the scenario leaves it open
  s.scheme.base_roll = s.base.align == "tangent" && s.base.roll_auto;
  return s;
}

}  // namespace

Scenario LoadScenario(const std::string& path) {
  try {
    return LoadFile(path);
  } catch (const YAML::Exception& e) {
    // anything yaml-cpp throws past the checks above still gets the one-line form
    throw YamlError(path, e.mark, "YAML error: " + e.msg);
  }
}

namespace {

// an upper bound of the curve's length (Bezier: its control polygon; helix: exact)
double LengthBound(const CurveSpec& c, const std::vector<Eigen::Vector3d>& pts) {
  if (c.type == "helix") return c.turns * std::hypot(2 * M_PI * c.radius, c.pitch);
  double len = 0;
  for (size_t i = 1; i < pts.size(); ++i) len += (pts[i] - pts[i - 1]).norm();
  return len;
}

// `c` (the scenario's curve or morph's target, at `key`) built and checked against the limits
Backbone BuildCurveAt(const Scenario& s, const CurveSpec& c, const std::string& key) {
  try {
    std::vector<Eigen::Vector3d> pts = c.file.empty() ? c.points : ReadPointsCsv(c.file);
    if (pts.size() > kMaxPolylinePoints)
      throw ScenarioError(c.file + ": " + std::to_string(pts.size()) + " points, more than " +
                          std::to_string(kMaxPolylinePoints));
    for (size_t i = 0; i < pts.size(); ++i)
      if (pts[i].cwiseAbs().maxCoeff() > kMaxCoordinate)
        throw ScenarioError((c.file.empty() ? s.path : c.file) + ": " + key + ": point " + std::to_string(i) +
                            " lies beyond 1e6 model units");
    const double points = LengthBound(c, pts) / c.spacing;
    std::ostringstream sp;
    sp << c.spacing;
    if (!(points <= kMaxCurvePoints))
      throw ScenarioError(s.path + ": " + key + ".spacing: " + sp.str() + " would give about " +
                          std::to_string(static_cast<long long>(std::min(points, 1e18))) +
                          " curve points (more than " + std::to_string(kMaxCurvePoints) +
                          "): raise the spacing or shorten the curve");
    CurveSpec read = c;  // the CSV file's points, read once
    read.points = std::move(pts);
    read.file.clear();
    return MakeCurve(read);
  } catch (const ScenarioError&) {
    throw;
  } catch (const std::exception& e) {
    const std::string what = e.what();
    // a CSV error already names its file and line
    if (!c.file.empty() && what.rfind(c.file, 0) == 0) throw ScenarioError(what);
    throw ScenarioError(s.path + ": " + key + ": " + what);
  }
}

}  // namespace

Backbone BuildCurve(const Scenario& s) { return BuildCurveAt(s, s.curve, "curve"); }

Pose BuildBase(const Scenario& s, const Backbone& curve, const Pose& model_base) {
  if (s.base.align == "model") return model_base;
  Pose X;
  X.p = s.base.has_pos ? s.base.pos : curve.point(0);
  if (s.base.align == "tangent") X.R = MinimalRotation(Eigen::Vector3d::UnitX(), curve.tangent(0));
  X.R = X.R * AxisRotation(Eigen::Vector3d::UnitX(), s.base.roll);
  return X;
}

Motion BuildMotion(const Scenario& s, const Backbone& curve, const Pose& base, double robot_length) {
  if (s.motion.type == "morph") BuildCurveAt(s, s.motion.to, "curve.motion.to");  // its limits, named
  try {
    return Motion(s.motion, curve, base, robot_length);
  } catch (const std::exception& e) {
    const std::string what = e.what();
    // a CSV error already names its file and line
    if (!s.motion.to.file.empty() && what.rfind(s.motion.to.file, 0) == 0) throw ScenarioError(OneLine(what));
    throw ScenarioError(OneLine(s.path + ": " + what));
  }
}

}  // namespace hyperfit
