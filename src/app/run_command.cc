// `hyperfit run` and `hyperfit compare` (built when the hyperfit_sim library is).
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "app/commands.h"
#include "io/report.h"
#include "sim/compare.h"
#include "sim/run.h"

namespace hf {

int RunCommand(const std::string& scenario, const Overrides& o, const std::string& out, bool render) {
  Problem p = LoadProblem(scenario, o);
  Scenario& s = p.scenario;
  if (!o.tip.empty()) {
    // --tip: one tip move, started once the shape has been reached (replaces sim.tip_targets)
    TipTarget t;
    t.time = s.sim.move_time;
    t.pos = Eigen::Vector3d(o.tip[0], o.tip[1], o.tip[2]);
    if (!t.pos.allFinite()) throw BadInput("--tip: values must be finite");
    if (s.sim.duration <= s.sim.move_time)
      throw BadInput("--tip: " + s.path + ": sim.duration leaves no time for a tip move after sim.move_time");
    s.sim.tip_targets = {t};
  }
  Scheme scheme(p.chain, s.scheme);
  const auto t0 = std::chrono::steady_clock::now();
  const SchemeResult r = SolveProblem(p, &scheme);
  const double solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  RunOptions ro;
  ro.out_dir = out.empty() ? "renders/" + s.name : out;
  ro.render = render;
  ro.progress = ::isatty(STDERR_FILENO) != 0;
  ro.solve_seconds = solve_seconds;
  RunOutcome res;
  try {
    res = RunScenario(s, p.model.get(), p.chain, p.curve, r, &scheme, ro);
  } catch (const std::invalid_argument& e) {
    throw BadInput(s.path + ": " + e.what());
  }
  const Json& fin = res.summary["final"];
  auto num = [&](const char* k) { return fin.contains(k) && fin[k].is_number() ? fin[k].get<double>() : NAN; };
  std::printf("%s: %s, t = %.3f s, final tip_error %.3e, tip_goal_error %.3e, shape_rms %.3e; wrote %s\n",
              s.name.c_str(), res.diverged ? "DIVERGED" : "ok", res.log.sim_time, num("tip_error"),
              num("tip_goal_error"), num("shape_rms"), ro.out_dir.c_str());
  if (!res.note.empty()) std::fprintf(stderr, "hyperfit: note: %s\n", res.note.c_str());
  if (res.diverged) {
    std::fprintf(stderr, "hyperfit: %s: simulation diverged: %s (log so far kept in %s)\n", s.name.c_str(),
                 res.log.divergence.c_str(), ro.out_dir.c_str());
    return kExitFailed;
  }
  return kExitOk;
}

int CompareCommand(const std::string& a, const std::string& b, double tol, const std::string& plot) {
  try {
    return CompareFiles(a, b, tol, plot, std::cout);
  } catch (const CompareInputError& e) {
    throw BadInput(e.what());
  }
}

}  // namespace hf
