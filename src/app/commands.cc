#include "app/commands.h"
#include "app/mpi_app.h"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "hyperfit/io/keyframe.h"
#include "hyperfit/io/report.h"
#include "hyperfit/scheme/bound.h"

namespace hyperfit {

namespace fs = std::filesystem;

namespace {
std::string Num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}
}  // namespace

void CheckOutputFolder(const std::string& option, const std::string& dir) {
  if (dir.empty()) throw BadInput(option + ": empty path");
  std::error_code ec;
  const fs::path p = fs::absolute(dir, ec);
  if (ec) throw BadInput(option + ": " + dir + ": " + ec.message());
  if (fs::exists(p, ec) && !fs::is_directory(p, ec)) throw BadInput(option + ": " + dir + ": exists and is not a folder");
  // the folders that would be made, outermost last
  std::vector<fs::path> made;
  for (fs::path d = p; !fs::exists(fs::symlink_status(d, ec)) && d.has_parent_path() && d.parent_path() != d;
       d = d.parent_path())
    made.push_back(d);
  std::string why;
  if (!made.empty() && !fs::is_directory(made.back().parent_path(), ec))
    why = made.back().parent_path().string() + " is not a folder";
  if (why.empty() && !made.empty()) {
    fs::create_directories(p, ec);
    if (ec) why = ec.message();
  }
  if (why.empty()) {
    // a probe file: some file systems allow nothing, some only folders
    const fs::path probe = p / (".hyperfit-probe-" + std::to_string(::getpid()));
    FILE* f = std::fopen(probe.c_str(), "wb");
    if (!f) why = std::string(std::strerror(errno));
    if (f) std::fclose(f);
    fs::remove(probe, ec);
  }
  for (const fs::path& d : made) fs::remove(d, ec);  // leave nothing behind (innermost first)
  if (!why.empty()) throw BadInput(option + ": " + dir + ": cannot write: " + why);
}

Problem LoadProblem(const std::string& scenario_path, const Overrides& o) {
  Problem p;
  try {
    p.scenario = LoadScenario(scenario_path);
  } catch (const ScenarioError& e) {
    throw BadInput(e.what());
  }
  Scenario& s = p.scenario;
  if (!o.method.empty()) {
    try {
      s.scheme.method = ParseMethod(o.method);
    } catch (const std::exception& e) {
      throw BadInput(std::string("--method: ") + e.what());
    }
  }
  if (o.has_k) {
    if (o.k < 1 || o.k > 6) throw BadInput("--k: " + std::to_string(o.k) + " out of range [1, 6]");
    s.scheme.fit.k = o.k;
    if (s.scheme.fit.commit > o.k)
      throw BadInput("--k: " + std::to_string(o.k) + " is below " + s.path + "'s scheme.commit (" +
                     std::to_string(s.scheme.fit.commit) + ")");
  }
  if (o.has_threads) {
    if (o.threads < 0 || o.threads > 256) throw BadInput("--threads: " + std::to_string(o.threads) + " out of range [0, 256]");
    s.scheme.threads = o.threads;
  }
  if (o.shifts >= 0) s.scheme.candidates.shifts = o.shifts;
  if (o.rolls > 0) s.scheme.candidates.rolls = o.rolls;
  if (!o.junctions.empty()) {
    if (o.junctions != "paper" && o.junctions != "candidates")
      throw BadInput("--junctions: '" + o.junctions + "' is not one of paper, candidates");
    if (o.junctions == "paper") UseEquationOneJunctions(&s.scheme);
  }
  LoadProblemModel(&p);
  p.curve = LoadProblemCurve(s, p.chain);
  p.base = BuildBase(s, p.curve, p.chain.model_base());
  if (!o.tip.empty() && o.tip.size() != 3) throw BadInput("--tip: expected X,Y,Z");
  return p;
}

void LoadProblemModel(Problem* problem) {
  Problem& p = *problem;
  Scenario& s = p.scenario;
  try {
    s.scheme.Check();
  } catch (const std::invalid_argument& e) {
    throw BadInput(s.path + ": " + e.what());
  }
  try {
    p.model = LoadModel(s.model);
    p.chain = Chain::FromModel(p.model.get(), s.model);
  } catch (const std::exception& e) {
    throw BadInput(e.what());
  }
  for (int i = 0; i < p.chain.joints(); ++i) {
    const Pose& L = p.chain.link(i);
    if (!L.p.allFinite() || !L.R.allFinite() || !p.chain.axis(i).allFinite() || !std::isfinite(p.chain.lower(i)) ||
        !std::isfinite(p.chain.upper(i)))
      throw BadInput(s.model + ": joint '" + p.chain.joint_name(i) + "': non-finite axis, position or range");
  }
  if (p.chain.joints() % s.scheme.module_joints != 0)
    throw BadInput(s.path + ": scheme.module_joints: modules of " + std::to_string(s.scheme.module_joints) +
                   " joints do not tile the " + std::to_string(p.chain.joints()) + " joints of " + s.model);
  const double limit = JointSpeedLimit(p.model.get(), p.chain);
  if (s.control.joint_speed_limit > limit * (1 + 1e-12))
    throw BadInput(s.path + ": control.joint_speed_limit: " + Num(s.control.joint_speed_limit) +
                   " rad/s is above the model's " + Num(limit) + " rad/s");
  const double module_length = p.chain.Sub(0, s.scheme.module_joints).length();
  if (!(module_length > 0))
    throw BadInput(s.model + ": a module of " + std::to_string(s.scheme.module_joints) + " joints has zero length");
  if (s.scheme.epsilon >= module_length)
    throw BadInput(s.path + ": scheme.epsilon: " + Num(s.scheme.epsilon) + " is not below a module's length (" +
                   Num(module_length) + ")");
  // the grid (its values per joint checked by FitParams::Check): it must overlap every joint's
  // range and stay a sane size (values^k per window)
  {
    const FitParams& f = s.scheme.fit;
    const double values = std::floor((f.q_max - f.q_min) / f.step + 1e-9) + 1;
    if (std::pow(values, f.k) > 1e10)
      throw BadInput(s.path + ": scheme.grid: " + std::to_string(static_cast<long long>(values)) + "^" +
                     std::to_string(f.k) + " grid points per window (more than 1e10): raise step_deg or lower k");
    for (int i = 0; i < p.chain.joints(); ++i)
      if (std::max(f.q_min, p.chain.lower(i)) > std::min(f.q_max, p.chain.upper(i)))
        throw BadInput(s.path + ": scheme.grid: [" + std::to_string(f.q_min / kDeg) + ", " +
                       std::to_string(f.q_max / kDeg) + "] deg does not overlap joint '" + p.chain.joint_name(i) +
                       "''s range [" + std::to_string(p.chain.lower(i) / kDeg) + ", " +
                       std::to_string(p.chain.upper(i) / kDeg) + "] deg");
  }
  const int modules = p.chain.joints() / s.scheme.module_joints;
  for (size_t i = 0; i < s.sim.faults.size(); ++i)
    if (s.sim.faults[i].module > modules)
      throw BadInput(s.path + ": sim.faults[" + std::to_string(i) + "].module: " +
                     std::to_string(s.sim.faults[i].module) + " but the robot has " + std::to_string(modules) +
                     " modules");
  if (!s.render.camera.empty() && mj_name2id(p.model.get(), mjOBJ_CAMERA, s.render.camera.c_str()) < 0)
    throw BadInput(s.path + ": render.camera: no camera named '" + s.render.camera + "' in " + s.model);
}

Backbone LoadProblemCurve(const Scenario& s, const Chain& chain) {
  const double module_length = chain.Sub(0, s.scheme.module_joints).length();
  Backbone curve;
  try {
    curve = BuildCurve(s);
  } catch (const ScenarioError& e) {
    throw BadInput(e.what());
  }
  if (curve.length() < module_length - s.scheme.epsilon)
    throw BadInput(s.path + ": curve: length " + std::to_string(curve.length()) + " is shorter than one module (" +
                   std::to_string(module_length) + ")");
  if (s.curve.spacing > s.scheme.epsilon)
    throw BadInput(s.path + ": curve.spacing: " + std::to_string(s.curve.spacing) +
                   " exceeds scheme.epsilon: no segment end within epsilon can be found");
  return curve;
}

SchemeResult SolveProblem(Problem& p, Scheme* scheme_out) {
  try {
    if (scheme_out) return scheme_out->Solve(p.curve, p.base);
    Scheme scheme(p.chain, p.scenario.scheme);
    return scheme.Solve(p.curve, p.base);
  } catch (const std::invalid_argument& e) {
    throw BadInput(p.scenario.path + ": scheme: " + e.what());
  }
}

void CheckOutputFile(const std::string& option, const std::string& path) {
  if (path.empty()) throw BadInput(option + ": empty path");
  std::error_code ec;
  const fs::path p = fs::absolute(path, ec);
  if (ec) throw BadInput(option + ": " + path + ": " + ec.message());
  if (fs::is_directory(p, ec)) throw BadInput(option + ": " + path + ": is a folder");
  const fs::path parent = p.parent_path();
  if (fs::exists(parent, ec) && !fs::is_directory(parent, ec))
    throw BadInput(option + ": " + path + ": " + parent.string() + " is not a folder");
  if (!fs::is_directory(parent, ec))
    throw BadInput(option + ": " + path + ": folder " + parent.string() + " does not exist");
  // a probe file in the folder (permission bits do not stop root; some file systems take nothing)
  const fs::path probe = parent / (".hyperfit-probe-" + std::to_string(::getpid()));
  FILE* f = std::fopen(probe.c_str(), "wb");
  if (!f) throw BadInput(option + ": " + path + ": cannot write: " + std::strerror(errno));
  std::fclose(f);
  fs::remove(probe, ec);
}

int SolveCommand(const std::string& scenario, const Overrides& o, const std::string& keyframe) {
  if (!keyframe.empty()) CheckOutputFile("--keyframe", keyframe);  // before any work
  std::string key;
  const Json j = SolveJson(scenario, o, keyframe.empty() ? nullptr : &key);
  if (!keyframe.empty()) {
    try {
      WriteFileAtomic(keyframe, key);
    } catch (const std::runtime_error& e) {
      throw BadInput(std::string("--keyframe: ") + e.what());
    }
  }
  std::cout << j.dump(2) << "\n";
  return kExitOk;
}

int GenCommand(const SnakeSpec& spec, const std::string& out, const std::string& scene) {
  // every path first: nothing is written unless everything can be
  if (!out.empty()) CheckOutputFile("--out", out);
  if (!scene.empty()) CheckOutputFile("--scene", scene);
  if (!out.empty() && !scene.empty() && fs::weakly_canonical(out) == fs::weakly_canonical(scene))
    throw BadInput("--scene: " + scene + ": the same file as --out");
  std::string robot, scene_xml;
  try {
    robot = SnakeXml(spec);
    // the scene includes the robot by its file name (the same folder)
    if (!scene.empty())
      scene_xml = SceneXml(spec, out.empty() ? spec.name + ".xml" : out.substr(out.find_last_of('/') + 1));
  } catch (const std::invalid_argument& e) {
    throw BadInput(std::string("gen: ") + e.what());
  }
  try {
    if (out.empty())
      std::cout << robot << std::flush;
    else
      WriteFileAtomic(out, robot);
    if (!scene.empty()) WriteFileAtomic(scene, scene_xml);
  } catch (const std::runtime_error& e) {
    throw BadInput(e.what());
  }
  return kExitOk;
}

Json SolveJson(const std::string& scenario, const Overrides& o, std::string* keyframe) {
  Problem p = LoadProblem(scenario, o);
  Scheme scheme(p.chain, p.scenario.scheme);
  if (MpiActive()) scheme.UseExecutor(MpiExecutorFor(p.chain.joints() / p.scenario.scheme.module_joints));
  const SchemeResult r = SolveProblem(p, &scheme);
  if (keyframe) {
    try {
      *keyframe = KeyframeXml(p.model.get(), p.chain, r.q, p.scenario.name, r.base);
    } catch (const std::invalid_argument& e) {
      throw BadInput(std::string("--keyframe: ") + e.what());
    }
  }
  Json j;
  j["scenario"] = p.scenario.name;
  j["model"] = p.scenario.model;
  j["k"] = p.scenario.scheme.fit.k;
  j["threads"] = p.scenario.scheme.threads;
  j.update(SolveReport(r, p.chain));
  if (MpiActive()) j["mpi"] = MpiReport();  // the solve's: before the bound and the tip move (local)
  if (o.bound > 0) {
    const ShapeBound b = BoundShape(scheme, p.curve, r, o.bound);
    auto finite_or_null = [](const std::vector<double>& v) {
      Json a = Json::array();
      for (double x : v) a.push_back(std::isfinite(x) ? Json(x) : Json(nullptr));
      return a;
    };
    j["bound"] = {{"starts", b.starts},
                  {"modules", b.modules},
                  {"modules_met", b.modules_met},
                  {"rms", b.shape.rms},
                  {"max", b.shape.max},
                  {"frechet", b.shape.frechet},
                  {"random_rms", b.random_shape.rms},
                  {"module_cost", finite_or_null(b.module_cost)},
                  {"method_cost", b.method_cost},
                  {"rms_over_bound", b.shape.rms > 0 ? r.shape.rms / b.shape.rms : 1.0},
                  {"q", b.q}};  // the bound's configuration (same base), for an independent check
  }
  if (!o.tip.empty()) {
    const Eigen::Vector3d tip(o.tip[0], o.tip[1], o.tip[2]);
    if (!tip.allFinite()) throw BadInput("--tip: values must be finite");
    const TipMoveResult t = scheme.MoveTip(r.q, r.base, tip);
    j["tip_move"] = {{"target", o.tip},
                     {"status", ToString(t.wln.status)},
                     {"iterations", t.wln.iterations},
                     {"tip_error", t.tip_error},
                     {"config_change", t.config_change},
                     {"max_body_motion", t.max_body_motion},
                     {"q", t.q}};
  }
  return j;
}

}  // namespace hyperfit

#ifndef HYPERFIT_HAVE_SIM
namespace hyperfit {
int RunCommand(const std::string&, const Overrides&, const std::string&, bool) {
  throw std::runtime_error("this build has no simulator (configure with the render/sim targets)");
}
int CompareCommand(const std::string&, const std::string&, double, const std::string&) {
  throw std::runtime_error("this build has no simulator (configure with the render/sim targets)");
}
}  // namespace hyperfit
#endif
