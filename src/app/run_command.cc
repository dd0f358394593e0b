// `hyperfit run` and `hyperfit compare` (built when the hyperfit_sim library is).
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>

#include "app/commands.h"
#include "app/mpi_app.h"
#include "hyperfit/control/base_roll.h"
#include "hyperfit/io/report.h"
#include "hyperfit/sim/compare.h"
#include "hyperfit/sim/run.h"

// Under LeakSanitizer (HYPERFIT_SANITIZE): Mesa's OSMesa keeps a small record per context for
// the life of the process, not ours to free.
extern "C" const char* __lsan_default_suppressions() { return "leak:libOSMesa.so\n"; }

namespace hyperfit {

namespace {

// --tip: one tip move, started once the shape has been reached (replaces sim.tip_targets)
void UseTipOption(const Overrides& o, Scenario* s) {
  if (o.tip.empty()) return;
  TipTarget t;
  t.time = s->sim.move_time;
  t.pos = Eigen::Vector3d(o.tip[0], o.tip[1], o.tip[2]);
  if (!t.pos.allFinite()) throw BadInput("--tip: values must be finite");
  if (s->sim.duration <= s->sim.move_time)
    throw BadInput("--tip: " + s->path + ": sim.duration leaves no time for a tip move after sim.move_time");
  s->sim.tip_targets = {t};
}

// the frames must fit the model's offscreen buffer
void CheckRenderSize(const Problem& p) {
  const Scenario& s = p.scenario;
  const int w = p.model->vis.global.offwidth, h = p.model->vis.global.offheight;
  if (s.render.width > w || s.render.height > h)
    throw BadInput(s.path + ": render.width/height: " + std::to_string(s.render.width) + "x" +
                   std::to_string(s.render.height) + " exceeds the model's offscreen buffer (" + std::to_string(w) +
                   "x" + std::to_string(h) + ", <visual><global offwidth offheight>)");
}

// what the run adds to its summary and timing: the stop reason and, under MPI, the transport's
// counters (`moving`: per tick too)
void AddRunExtras(bool moving, RunOptions* ro) {
  if (!MpiActive()) {
    ro->extend = [](const SimLog& log, Json* summary, Json*) {
      if (!log.stopped.empty()) (*summary)["stopped"] = log.stopped;
    };
    return;
  }
  // per tick: the messages, bytes, round trips, late modules and each rank's CPU time (the
  // first solve's counters are timing.json's mpi_first_solve)
  MpiTickRow();
  const Json first_solve_mpi = MpiReport();
  if (moving) {
    ro->extra_columns = MpiTickColumns();
    ro->extra_row = [] { return MpiTickRow(); };
  }
  ro->extend = [first_solve_mpi](const SimLog& log, Json* summary, Json* timing) {
    (*timing)["mpi_first_solve"] = first_solve_mpi;  // the counters after the first solve
    (*timing)["mpi"] = MpiReport();                  // ... and after the whole run
    // the transport's columns go with the other times: the summary stays the threaded run's
    if (summary->contains("ticks"))
      for (const std::string& c : MpiTickColumns())
        if ((*summary)["ticks"].contains(c)) {
          (*timing)["ticks"][c] = (*summary)["ticks"][c];
          (*summary)["ticks"].erase(c);
        }
    // (only when a module was late)
    Json late = Json::array();
    for (const std::string& n : MpiLateNotes()) late.push_back(n);
    if (!late.empty()) (*summary)["mpi_late"] = late;
    if (!log.stopped.empty()) (*summary)["stopped"] = log.stopped;
  };
}

// runs `run`; the folders it made for ro.out_dir are removed again if it fails (nothing
// half-written)
template <class Run>
RunOutcome RunInFreshFolders(const Scenario& s, const RunOptions& ro, Run run) {
  std::vector<std::filesystem::path> made;
  for (std::filesystem::path d = std::filesystem::absolute(ro.out_dir);
       !std::filesystem::exists(d) && d.has_parent_path() && d.parent_path() != d; d = d.parent_path())
    made.push_back(d);
  auto remove_made = [&] {
    std::error_code ec;
    for (const std::filesystem::path& d : made)
      if (std::filesystem::is_directory(d, ec) && std::filesystem::is_empty(d, ec)) std::filesystem::remove(d, ec);
  };
  try {
    return run();
  } catch (const std::invalid_argument& e) {
    remove_made();
    throw BadInput(s.path + ": " + e.what());
  } catch (...) {
    remove_made();
    throw;
  }
}

const char* RunState(const RunOutcome& res) {
  return res.diverged ? "DIVERGED" : !res.log.stopped.empty() ? "STOPPED" : "ok";
}

// the run's one line on stdout (`res` not const: a missing key reads as null)
void PrintRunLine(const Scenario& s, RunOutcome& res, const RunOptions& ro, bool moving) {
  if (moving) {
    // the wall-clock columns (solve_seconds, overrun) are in timing.json, the rest in the summary
    auto stat = [&](const char* k, const char* which) {
      for (const Json* t : {&res.summary["ticks"], &res.timing["ticks"]})
        if (t->contains(k) && (*t)[k][which].is_number()) return (*t)[k][which].get<double>();
      return static_cast<double>(NAN);
    };
    std::printf("%s: %s, t = %.3f s, %ld ticks (%d overruns, %d rechosen), median shape_rms %.3e (kinematic %.3e), "
                "worst shape_max %.3e, median solve %.3e s; wrote %s\n",
                s.name.c_str(), RunState(res), res.log.sim_time, res.summary["control"]["ticks"].get<long>(),
                res.timing["control"]["overruns"].get<int>(), res.summary["control"]["rechosen"].get<int>(),
                stat("shape_rms", "median"), stat("kin_shape_rms", "median"), stat("shape_max", "worst"),
                stat("solve_seconds", "median"), ro.out_dir.c_str());
  } else {
    const Json& fin = res.summary["final"];
    auto num = [&](const char* k) { return fin.contains(k) && fin[k].is_number() ? fin[k].get<double>() : NAN; };
    std::printf("%s: %s, t = %.3f s, final tip_error %.3e, tip_goal_error %.3e, shape_rms %.3e; wrote %s\n",
                s.name.c_str(), RunState(res), res.log.sim_time, num("tip_error"), num("tip_goal_error"),
                num("shape_rms"), ro.out_dir.c_str());
  }
}

// the run's notes, warnings and faults on stderr (never an unseen one); returns the exit code
int ReportRunProblems(const Scenario& s, RunOutcome& res, const RunOptions& ro) {
  if (!res.note.empty()) std::fprintf(stderr, "hyperfit: note: %s\n", res.note.c_str());
  const Json& w = res.summary["warnings"];
  long mj_warnings = 0;
  for (int k = 0; k < mjNWARNING; ++k) mj_warnings += w[WarningName(k)].get<long>();
  if (mj_warnings > 0 || w["reported"].get<long>() > 0)
    std::fprintf(stderr, "hyperfit: warning: %s: %ld MuJoCo warning(s) (see summary.json \"warnings\")%s%s\n",
                 s.name.c_str(), std::max(mj_warnings, w["reported"].get<long>()),
                 w.contains("last") ? ": last: " : "", w.contains("last") ? w["last"].get<std::string>().c_str() : "");
  for (const FaultRecord& f : res.log.faults)
    std::fprintf(stderr, "hyperfit: fault: %s: t = %.3f s: %s in module %d: %s%s%s\n", s.name.c_str(), f.time,
                 f.kind.c_str(), f.module, f.message.c_str(), f.status.empty() ? "" : "; status ", f.status.c_str());
  if (!res.log.failed_modules.empty())
    std::fprintf(stderr, "hyperfit: warning: %s: %zu module(s) hold their previous target (failed controller)\n",
                 s.name.c_str(), res.log.failed_modules.size());
  for (const std::string& n : MpiLateNotes()) std::fprintf(stderr, "hyperfit: warning: %s: %s\n", s.name.c_str(), n.c_str());
  if (!res.log.stopped.empty()) {
    std::fprintf(stderr, "hyperfit: %s: stopped at t = %.3f s: %s (log and summary so far kept in %s)\n", s.name.c_str(),
                 res.log.sim_time, res.log.stopped.c_str(), ro.out_dir.c_str());
    return kExitFailed;
  }
  if (res.diverged) {
    std::fprintf(stderr, "hyperfit: %s: simulation diverged: %s (log so far kept in %s)\n", s.name.c_str(),
                 res.log.divergence.c_str(), ro.out_dir.c_str());
    return kExitFailed;
  }
  return kExitOk;
}

}  // namespace

std::unique_ptr<Motion> StartMotion(Problem* p) {
  const Scenario& s = p->scenario;
  if (!s.sim.tip_targets.empty() || !s.sim.faults.empty())
    throw BadInput(s.path + ": sim.tip_targets/sim.faults: not with curve.motion (a moving scenario's ticks)");
  try {
    auto motion = std::make_unique<Motion>(BuildMotion(s, p->curve, p->base, p->chain.length()));
    if (s.motion.type == "follow_the_leader" && s.scheme.base_roll) {
      // the slide cannot roll the base: one roll for the whole path, chosen before it starts
      const BaseRollChoice roll = ChooseBaseRoll(p->chain, s.scheme, *motion);
      p->base.R = p->base.R * AxisRotation(Eigen::Vector3d::UnitX(), roll.roll);
      p->scenario.base.roll += roll.roll;
      p->scenario.base.roll_chosen = true;
      p->scenario.scheme.base_roll = false;
      motion = std::make_unique<Motion>(BuildMotion(s, p->curve, p->base, p->chain.length()));
    }
    const Motion::Sample s0 = motion->At(0);
    p->curve = s0.curve;
    p->base = s0.base;
    return motion;
  } catch (const ScenarioError& e) {
    throw BadInput(e.what());
  }
}

int RunCommand(const std::string& scenario, const Overrides& o, const std::string& out, bool render) {
  Problem p = LoadProblem(scenario, o);
  Scenario& s = p.scenario;
  UseTipOption(o, &s);
  const std::string out_dir = out.empty() ? "renders/" + s.name : out;
  CheckOutputFolder("--out", out_dir);  // before any work: a bad output path is bad input
  if (render && RenderAvailable()) CheckRenderSize(p);
  // a moving scenario starts from a cold solve of its curve at t = 0
  const bool moving = !s.motion.type.empty();
  const std::unique_ptr<Motion> motion = moving ? StartMotion(&p) : nullptr;
  Scheme scheme(p.chain, s.scheme);
  if (MpiActive()) scheme.UseExecutor(MpiExecutorFor(p.chain.joints() / s.scheme.module_joints));
  const auto t0 = std::chrono::steady_clock::now();
  const SchemeResult r = SolveProblem(p, &scheme);
  const double solve_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  RunOptions ro;
  ro.out_dir = out_dir;
  ro.render = render;
  ro.progress = ::isatty(STDERR_FILENO) != 0;
  ro.solve_seconds = solve_seconds;
  AddRunExtras(moving, &ro);
  RunOutcome res = RunInFreshFolders(s, ro, [&] {
    return moving ? RunMovingScenario(s, p.model.get(), p.chain, *motion, r, &scheme, ro)
                  : RunScenario(s, p.model.get(), p.chain, p.curve, r, &scheme, ro);
  });
  PrintRunLine(s, res, ro, moving);
  return ReportRunProblems(s, res, ro);
}

int CompareCommand(const std::string& a, const std::string& b, double tol, const std::string& plot) {
  try {
    return CompareFiles(a, b, tol, plot, std::cout);
  } catch (const CompareInputError& e) {
    throw BadInput(e.what());
  }
}

}  // namespace hyperfit
