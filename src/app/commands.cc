#include "app/commands.h"

#include <cmath>
#include <iostream>

#include "io/report.h"

namespace hf {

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
  if (o.k != 0) {
    if (o.k < 1 || o.k > 6) throw BadInput("--k: " + std::to_string(o.k) + " out of range [1, 6]");
    s.scheme.fit.k = o.k;
  }
  if (o.threads >= 0) s.scheme.threads = o.threads;
  if (!o.junctions.empty()) {
    if (o.junctions != "paper" && o.junctions != "feasible")
      throw BadInput("--junctions: '" + o.junctions + "' is not one of paper, feasible");
    s.scheme.junctions.feasible = o.junctions == "feasible";
  }
  if (o.beam > 0) s.scheme.junctions.beam = o.beam;
  if (o.rolls > 0) s.scheme.junctions.rolls = o.rolls;
  if (s.scheme.fit.k > s.scheme.module_joints)
    throw BadInput(s.path + ": scheme.k: k = " + std::to_string(s.scheme.fit.k) + " is larger than a module (" +
                   std::to_string(s.scheme.module_joints) + " joints)");
  try {
    p.model = LoadModel(s.model);
    p.chain = Chain::FromModel(p.model.get(), s.model);
  } catch (const std::exception& e) {
    throw BadInput(e.what());
  }
  if (p.chain.joints() % s.scheme.module_joints != 0)
    throw BadInput(s.path + ": scheme.module_joints: modules of " + std::to_string(s.scheme.module_joints) +
                   " joints do not tile the " + std::to_string(p.chain.joints()) + " joints of " + s.model);
  try {
    p.curve = BuildCurve(s);
  } catch (const ScenarioError& e) {
    throw BadInput(e.what());
  }
  if (p.curve.length() < p.chain.Sub(0, s.scheme.module_joints).length() - s.scheme.epsilon)
    throw BadInput(s.path + ": curve: length " + std::to_string(p.curve.length()) +
                   " is shorter than one module (" + std::to_string(p.chain.Sub(0, s.scheme.module_joints).length()) + ")");
  if (s.curve.spacing > s.scheme.epsilon)
    throw BadInput(s.path + ": curve.spacing: " + std::to_string(s.curve.spacing) +
                   " exceeds scheme.epsilon: no segment end within epsilon can be found");
  p.base = BuildBase(s, p.curve, p.chain.model_base());
  if (!o.tip.empty() && o.tip.size() != 3) throw BadInput("--tip: expected X,Y,Z");
  return p;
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

int SolveCommand(const std::string& scenario, const Overrides& o) {
  Problem p = LoadProblem(scenario, o);
  Scheme scheme(p.chain, p.scenario.scheme);
  const SchemeResult r = SolveProblem(p, &scheme);
  Json j;
  j["scenario"] = p.scenario.name;
  j["model"] = p.scenario.model;
  j["k"] = p.scenario.scheme.fit.k;
  j["threads"] = p.scenario.scheme.threads;
  j.update(SolveReport(r, p.chain));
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
                  {"rms_over_bound", b.shape.rms > 0 ? r.shape.rms / b.shape.rms : 1.0}};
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
  std::cout << j.dump(2) << "\n";
  return kExitOk;
}

}  // namespace hf

#ifndef HYPERFIT_HAVE_SIM
namespace hf {
int RunCommand(const std::string&, const Overrides&, const std::string&, bool) {
  throw std::runtime_error("this build has no simulator (configure with the render/sim targets)");
}
int CompareCommand(const std::string&, const std::string&, double, const std::string&) {
  throw std::runtime_error("this build has no simulator (configure with the render/sim targets)");
}
}  // namespace hf
#endif
