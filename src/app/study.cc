#include "app/study.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include <Eigen/Geometry>

#include "app/commands.h"
#include "app/mpi_app.h"
#include "app/study_common.h"
#include "hyperfit/io/report.h"
#include "hyperfit/scheme/bound.h"

namespace hyperfit {
namespace {

// Bézier derivative control points
std::vector<Eigen::Vector3d> Derivative(const std::vector<Eigen::Vector3d>& c) {
  std::vector<Eigen::Vector3d> d;
  const double n = static_cast<double>(c.size()) - 1;
  for (size_t i = 0; i + 1 < c.size(); ++i) d.push_back(n * (c[i + 1] - c[i]));
  return d;
}

// arc length and largest curvature of a Bézier curve (dense sampling)
void Measure(const std::vector<Eigen::Vector3d>& c, double* length, double* max_curvature) {
  const std::vector<Eigen::Vector3d> d1 = Derivative(c), d2 = Derivative(d1);
  const int n = 4000;
  double len = 0, kmax = 0;
  Eigen::Vector3d prev = BezierPoint(c, 0);
  for (int i = 0; i <= n; ++i) {
    const double t = static_cast<double>(i) / n;
    if (i > 0) {
      const Eigen::Vector3d p = BezierPoint(c, t);
      len += (p - prev).norm();
      prev = p;
    }
    const Eigen::Vector3d v = BezierPoint(d1, t), a = d2.empty() ? Eigen::Vector3d::Zero() : BezierPoint(d2, t);
    const double speed = v.norm();
    const double k = speed > 1e-12 ? v.cross(a).norm() / (speed * speed * speed) : INFINITY;
    kmax = std::max(kmax, k);
  }
  *length = len;
  *max_curvature = kmax;
}

// what one curve gave
struct Outcome {
  RandomCurve curve;
  bool solved = false;         // no exception
  std::string error;
  bool finite = true;          // every q and metric finite
  bool all_met = false;        // every full module's junction within 1e-6 / 1e-6 rad
  double tip_error = NAN, tip_angle_error = NAN, shape_rms = NAN, shape_max = NAN;
  double max_junction_pos = 0, max_junction_rot = 0;
  double seconds = 0;
  double survey_seconds = 0, solve_seconds = 0;  // the surveys and the choice; the module solves
  std::string plan;                 // how the junctions were chosen (candidates, escalated, eq1)
  int tests = 0;                    // reachability tests of the module controllers
  int start_modules = 0;            // modules that ran extra starts
  double main_cpu = 0, max_module_cpu = 0, mean_module_cpu = 0;  // load per controller (s)
  std::vector<std::string> status;  // per module
  std::string mode;                 // failure mode ("" when all met)
  // with --shape N: the single controller's shape, the bound (best of N random starts per
  // module with the same junctions) and the verdict
  double single_rms = NAN, bound_rms = NAN;
  double plain_seconds = NAN;  // the plain modular scheme (Eq. 1's junctions, one start) on the curve
  double eq1_rms = NAN;        // the same scheme with Eq. 1's junctions ...
  bool eq1_met = false;        // ... and whether it met them all
  std::vector<double> q, single_q, bound_q;  // for an independent check (scripts/check_study.py)
  Pose base, single_base;
  double covered = NAN, single_covered = NAN;
  bool shape_ok = false;            // rms <= 1.1 single, or the bound > 1.1 single and rms <= 1.1 bound
  std::string shape_error;          // the single method or the bound failed
};

constexpr double kPosTol = 1e-6, kRotTol = 1e-6;
constexpr double kShapeRatio = 1.1;  // the shape check: RMS within 1.1 x single (or x the bound)

}  // namespace

RandomCurve RandomReachableBezier(const CurveGenerator& g, double robot_length, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  RandomCurve out;
  for (int attempt = 0;; ++attempt) {
    std::vector<Eigen::Vector3d> c{Eigen::Vector3d::Zero()};
    Eigen::Vector3d dir = Eigen::Vector3d::UnitX();
    for (int i = 0; i < g.degree; ++i) {
      if (i > 0) {
        // turn the heading by up to max_turn about a random axis normal to it
        Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();
        if (!g.planar) {
          Eigen::Vector3d v(normal(rng), normal(rng), normal(rng));
          v -= v.dot(dir) * dir;
          if (v.norm() > 1e-9) axis = dir.cross(v).normalized();
        }
        const double turn = u01(rng) * g.max_turn_deg * M_PI / 180;
        const double sign = g.planar && u01(rng) < 0.5 ? -1.0 : 1.0;
        dir = (Eigen::AngleAxisd(sign * turn, axis) * dir).normalized();
      }
      const double leg = 1.0 + g.step_spread * (2 * u01(rng) - 1);
      c.push_back(c.back() + leg * dir);
    }
    double len = 0, kmax = 0;
    Measure(c, &len, &kmax);
    const double want = robot_length * (g.min_length + (g.max_length - g.min_length) * u01(rng));
    const double scale = want / len;
    for (Eigen::Vector3d& p : c) p *= scale;
    kmax /= scale;
    if (kmax <= g.max_curvature || attempt >= 100000) {
      out.control = c;
      out.length = want;
      out.max_curvature = kmax;
      out.rejected = attempt;
      return out;
    }
  }
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return NAN;
  std::sort(v.begin(), v.end());
  const double x = p * (v.size() - 1);
  const size_t i = static_cast<size_t>(std::floor(x));
  const size_t j = std::min(i + 1, v.size() - 1);
  return v[i] + (x - i) * (v[j] - v[i]);
}

Json Finite(double x) { return std::isfinite(x) ? Json(x) : Json(nullptr); }

Json Distribution(const std::vector<double>& v) {
  double mean = 0;
  for (double x : v) mean += x;
  mean = v.empty() ? NAN : mean / v.size();
  return {{"mean", Finite(mean)},           {"p10", Finite(Percentile(v, 0.1))}, {"median", Finite(Percentile(v, 0.5))},
          {"p90", Finite(Percentile(v, 0.9))}, {"p99", Finite(Percentile(v, 0.99))}, {"max", Finite(Percentile(v, 1.0))}};
}

Json PoseJson(const Pose& X) {
  const Eigen::Quaterniond qb(X.R);
  return Json{{"pos", {X.p.x(), X.p.y(), X.p.z()}}, {"quat", {qb.w(), qb.x(), qb.y(), qb.z()}}};
}

StudySetup SetUpStudy(const StudyOptions& o) {
  Overrides ov;
  ov.method = o.method;
  ov.has_k = o.k != 0;  // 0: the scenario's
  ov.k = o.k;
  ov.junctions = o.junctions;
  ov.shifts = o.shifts;
  ov.rolls = o.rolls;
  StudySetup st;
  st.problem = LoadProblem(o.scenario, ov);
  st.problem.scenario.base.has_pos = false;  // the root body at each curve's start
  st.params = st.problem.scenario.scheme;
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  st.params.threads = o.threads > 0 ? o.threads : cores;  // 1 by default: parallel over curves instead
  st.jobs = o.jobs > 0 ? o.jobs : cores;
  st.robot_length = st.problem.chain.length();
  return st;
}

void CheckJsonOption(const std::string& json) {
  if (json.empty()) return;
  const std::filesystem::path parent = std::filesystem::absolute(json).parent_path();
  if (std::filesystem::is_directory(json)) throw BadInput("--json: " + json + ": is a folder");
  if (!std::filesystem::is_directory(parent)) throw BadInput("--json: " + json + ": folder " + parent.string() + " does not exist");
  CheckOutputFolder("--json", parent.string());
}

namespace {

// fails before the work, not after it (and leaves nothing behind)
void CheckStudyOptions(const StudyOptions& o) {
  if (o.curves < 1 || o.curves > 1000000) throw BadInput("--curves: " + std::to_string(o.curves) + " out of range [1, 1000000]");
  if (o.jobs < 0 || o.jobs > 256) throw BadInput("--jobs: " + std::to_string(o.jobs) + " out of range [0, 256]");
  const CurveGenerator& g = o.generator;
  if (g.degree < 2 || g.degree > 20) throw BadInput("--degree: " + std::to_string(g.degree) + " out of range [2, 20]");
  if (!(g.max_curvature > 0) || !std::isfinite(g.max_curvature))
    throw BadInput("--max-curvature: must be a positive number");
  CheckJsonOption(o.json);
  if (o.reachable) CheckReachableOptions(o);
}

// the curves, before any solve (one generator per curve: independent of the job count)
std::vector<Outcome> GenerateCurves(const StudyOptions& o, double robot_length) {
  std::vector<Outcome> out(o.curves);
  for (int i = 0; i < o.curves; ++i) {
    std::seed_seq seq{static_cast<std::uint32_t>(o.seed), static_cast<std::uint32_t>(o.seed >> 32),
                      static_cast<std::uint32_t>(i)};
    std::mt19937_64 rng(seq);
    out[i].curve = RandomReachableBezier(o.generator, robot_length, rng);
  }
  return out;
}

// the schemes one job solves with: the study's and, with --shape, the ones it is compared with
struct Solvers {
  Scheme scheme;
  std::unique_ptr<Scheme> single, plain, eq1;  // the single method; Eq. 1's junctions, one start; with all starts

  Solvers(const Chain& chain, const SchemeParams& params, bool shape, const std::shared_ptr<ModuleExecutor>& mpi)
      : scheme(chain, params) {
    if (mpi) scheme.UseExecutor(mpi);
    if (!shape) return;
    SchemeParams single_params = params;
    single_params.method = Method::kSingle;
    SchemeParams eq1_params = params;
    UseEquationOneJunctions(&eq1_params);
    SchemeParams plain_params = eq1_params;
    plain_params.refine.starts = 0;
    single = std::make_unique<Scheme>(chain, single_params);
    plain = std::make_unique<Scheme>(chain, plain_params);
    eq1 = std::make_unique<Scheme>(chain, eq1_params);
  }
};

// a solve's times and load
void RecordTimes(const SchemeResult& x, Outcome* r) {
  r->seconds = x.seconds;
  r->survey_seconds = x.survey_seconds;
  r->solve_seconds = x.solve_seconds;
  r->main_cpu = x.load.main.cpu_seconds;
  double sum = 0, most = 0;
  int count = 0;
  for (const Load& l : x.load.modules) {
    if (l.cpu_seconds <= 0) continue;
    sum += l.cpu_seconds;
    most = std::max(most, l.cpu_seconds);
    ++count;
  }
  r->max_module_cpu = most;
  r->mean_module_cpu = count ? sum / count : 0;
}

// the solve's result, its junction errors and whether it met them all; returns the modules
// that did not converge ("<status> in module <j>")
std::vector<std::string> RecordResult(const SchemeResult& res, Outcome* r) {
  r->solved = true;
  RecordTimes(res, r);
  r->plan = !res.choice.surveyed ? "eq1" : !res.choice.complete ? "eq1 fallback"
            : res.choice.escalated ? "escalated" : "candidates";
  r->tests = res.choice.tests;
  for (const ModuleReport& m : res.modules) r->start_modules += m.solution.starts > 0 ? 1 : 0;
  r->tip_error = res.tip_error;
  r->tip_angle_error = res.tip_angle_error;
  r->shape_rms = res.shape.rms;
  r->shape_max = res.shape.max;
  r->q = res.q;
  r->base = res.base;
  r->covered = res.segmentation.covered_length;
  for (double v : res.q) r->finite = r->finite && std::isfinite(v);
  for (double v : {res.tip_error, res.tip_angle_error, res.shape.rms, res.shape.max})
    r->finite = r->finite && std::isfinite(v);
  bool met = res.segmentation.controlled_modules > 0;
  std::vector<std::string> bad;
  for (size_t j = 0; j < res.modules.size(); ++j) {
    const ModuleReport& m = res.modules[j];
    r->status.push_back(ToString(m.solution.status));
    if (m.kind != ModuleKind::kFull) continue;
    r->finite = r->finite && std::isfinite(m.junction_pos_error) && std::isfinite(m.junction_rot_error);
    r->max_junction_pos = std::max(r->max_junction_pos, m.junction_pos_error);
    r->max_junction_rot = std::max(r->max_junction_rot, m.junction_rot_error);
    if (!(m.junction_pos_error <= kPosTol && m.junction_rot_error <= kRotTol)) met = false;
    if (m.solution.status != SolveStatus::kConverged)
      bad.push_back(std::string(ToString(m.solution.status)) + " in module " + std::to_string(j + 1));
  }
  r->all_met = met && r->finite;
  return bad;
}

// --shape: the times against the plain scheme's, the shape against the single method's, Eq. 1's
// junctions' and the bound's (curve `i`: the bound's seed)
void CheckShape(Solvers& sv, const Backbone& curve, const Pose& base, const SchemeResult& res, const StudyOptions& o,
                int i, Outcome* r) {
  try {
    // the times side by side: the fastest of `repeat` alternating runs of each
    r->plain_seconds = INFINITY;
    for (int k = 0; k < o.repeat; ++k) {
      if (k > 0) {
        const SchemeResult again = sv.scheme.Solve(curve, base);
        if (again.seconds < r->seconds) RecordTimes(again, r);
      }
      r->plain_seconds = std::min(r->plain_seconds, sv.plain->Solve(curve, base).seconds);
    }
    const SchemeResult re = sv.eq1->Solve(curve, base);
    r->eq1_rms = re.shape.rms;
    r->eq1_met = re.all_met;
    const SchemeResult rs = sv.single->Solve(curve, base);
    r->single_rms = rs.shape.rms;
    r->single_q = rs.q;
    r->single_base = rs.base;
    r->single_covered = rs.segmentation.covered_length;
    const ShapeBound b = BoundShape(sv.scheme, curve, res, o.shape_starts, static_cast<unsigned>(i + 1));
    r->bound_rms = b.shape.rms;
    r->bound_q = b.q;
    r->shape_ok = r->shape_rms <= kShapeRatio * r->single_rms ||
                  (r->bound_rms > kShapeRatio * r->single_rms && r->shape_rms <= kShapeRatio * r->bound_rms);
  } catch (const std::exception& e) {
    r->shape_error = e.what();
  }
}

// the failure mode of a solved curve ("" when every junction is met)
std::string FailureMode(const Outcome& r, const std::vector<std::string>& bad) {
  if (!r.finite) return "non-finite result";
  if (r.all_met) return "";
  if (bad.empty()) return "modules converged, assembled junction off";
  std::string mode;
  for (const std::string& b : bad) mode += (mode.empty() ? "" : " + ") + b;
  return mode;
}

// curve `i`: solved, checked and, with --shape, compared
void SolveCurve(Solvers& sv, const StudySetup& st, const StudyOptions& o, int i, Outcome* r) {
  const Scenario& s = st.problem.scenario;
  try {
    const Backbone curve = BezierBackbone(r->curve.control, s.curve.spacing);
    const Pose base = BuildBase(s, curve, st.problem.chain.model_base());
    const SchemeResult res = sv.scheme.Solve(curve, base);
    const std::vector<std::string> bad = RecordResult(res, r);
    if (sv.single) CheckShape(sv, curve, base, res, o, i, r);
    r->mode = FailureMode(*r, bad);
  } catch (const std::exception& e) {
    r->error = e.what();
    r->mode = "exception";
  }
}

// every curve, on st.jobs threads; returns the wall time (s)
double SolveCurves(const StudySetup& st, const StudyOptions& o, std::vector<Outcome>* out) {
  // --mpi: every curve's module calls go to the module ranks (the curves stay on these jobs)
  const std::shared_ptr<ModuleExecutor> mpi = MpiExecutorFor(st.problem.chain.joints() / st.params.module_joints);
  return ForEachOnJobs(
      o.curves, st.jobs, o.progress, [&] { return Solvers(st.problem.chain, st.params, o.shape_starts > 0, mpi); },
      [&](Solvers& sv, int i) { SolveCurve(sv, st, o, i, &(*out)[i]); });
}

// the study's totals over every curve
struct Totals {
  int met = 0, solved = 0, nonfinite = 0, rejected = 0;
  int shape_single = 0, shape_bound = 0, shape_fail = 0, success = 0;
  std::vector<double> over_single, over_bound, over_plain, survey_secs, solve_secs, plain_secs, over_eq1;
  std::vector<double> main_share, module_balance;
  int within_2x = 0, eq1_met = 0, worse_than_eq1 = 0;
  double sum_seconds = 0, sum_plain = 0;
  std::map<std::string, int> modes, module_status;
  std::vector<double> tip, tip_angle, rms, shape_max, secs, length, kappa, jpos, jrot;
};

// a solved curve's --shape comparison, added to `t`
void AddShape(const Outcome& r, Totals* t) {
  if (!r.shape_error.empty() || !(r.shape_ok)) ++t->shape_fail;
  else if (r.shape_rms <= kShapeRatio * r.single_rms) ++t->shape_single;
  else ++t->shape_bound;
  t->success += r.all_met && r.shape_ok ? 1 : 0;
  if (!r.shape_error.empty()) return;
  t->over_single.push_back(r.shape_rms / r.single_rms);
  t->over_bound.push_back(r.shape_rms / r.bound_rms);
  t->over_plain.push_back(r.seconds / r.plain_seconds);
  t->within_2x += r.seconds <= 2 * r.plain_seconds ? 1 : 0;
  t->sum_seconds += r.seconds;
  t->sum_plain += r.plain_seconds;
  t->plain_secs.push_back(r.plain_seconds);
  if (r.eq1_met) {
    ++t->eq1_met;
    t->over_eq1.push_back(r.shape_rms / r.eq1_rms);
    t->worse_than_eq1 += r.shape_rms > r.eq1_rms * (1 + 1e-9) ? 1 : 0;
  }
}

Totals Aggregate(const std::vector<Outcome>& out, bool shape) {
  Totals t;
  for (const Outcome& r : out) {
    t.rejected += r.curve.rejected;
    t.length.push_back(r.curve.length);
    t.kappa.push_back(r.curve.max_curvature);
    if (!r.solved) {
      ++t.modes[r.mode];
      continue;
    }
    ++t.solved;
    t.met += r.all_met ? 1 : 0;
    t.nonfinite += r.finite ? 0 : 1;
    if (!r.all_met) ++t.modes[r.mode];
    for (const std::string& st : r.status) ++t.module_status[st];
    t.tip.push_back(r.tip_error);
    t.tip_angle.push_back(r.tip_angle_error);
    t.rms.push_back(r.shape_rms);
    t.shape_max.push_back(r.shape_max);
    t.secs.push_back(r.seconds);
    t.survey_secs.push_back(r.survey_seconds);
    t.solve_secs.push_back(r.solve_seconds);
    if (r.mean_module_cpu > 0) {
      t.main_share.push_back(r.main_cpu / (r.main_cpu + r.mean_module_cpu * r.status.size()));
      t.module_balance.push_back(r.max_module_cpu / r.mean_module_cpu);
    }
    t.jpos.push_back(r.max_junction_pos);
    t.jrot.push_back(r.max_junction_rot);
    if (shape) AddShape(r, &t);
  }
  return t;
}

double SumOverPlain(const Totals& t) { return t.sum_plain > 0 ? t.sum_seconds / t.sum_plain : NAN; }

Json SummaryJson(const Totals& t, const StudyOptions& o, double wall) {
  Json summary;
  summary["curves"] = o.curves;
  summary["solved"] = t.solved;
  summary["all_constraints_met"] = t.met;
  summary["success_rate"] = static_cast<double>(t.met) / o.curves;
  summary["non_finite"] = t.nonfinite;
  summary["failure_modes"] = t.modes;
  summary["module_status"] = t.module_status;
  summary["tip_error"] = Distribution(t.tip);
  summary["tip_angle_error"] = Distribution(t.tip_angle);
  summary["max_junction_pos_error"] = Distribution(t.jpos);
  summary["max_junction_rot_error"] = Distribution(t.jrot);
  summary["shape_rms"] = Distribution(t.rms);
  summary["shape_max"] = Distribution(t.shape_max);
  summary["solve_seconds"] = Distribution(t.secs);
  summary["survey_seconds"] = Distribution(t.survey_secs);
  summary["module_solve_seconds"] = Distribution(t.solve_secs);
  summary["main_cpu_share"] = Distribution(t.main_share);
  summary["largest_module_over_mean"] = Distribution(t.module_balance);
  summary["wall_seconds"] = wall;
  summary["curve_length"] = Distribution(t.length);
  summary["curve_max_curvature"] = Distribution(t.kappa);
  summary["rejected_walks"] = t.rejected;
  if (o.shape_starts > 0) {
    summary["shape_check"] = {{"bound_starts", o.shape_starts},
                              {"within_1.1_single", t.shape_single},
                              {"within_1.1_bound_where_single_impossible", t.shape_bound},
                              {"failed", t.shape_fail},
                              {"rms_over_single", Distribution(t.over_single)},
                              {"rms_over_bound", Distribution(t.over_bound)},
                              {"seconds_over_plain", Distribution(t.over_plain)},
                              {"plain_seconds", Distribution(t.plain_secs)},
                              {"within_2x_plain", t.within_2x},
                              {"sum_seconds_over_sum_plain", SumOverPlain(t)},
                              {"eq1_all_met", t.eq1_met},
                              {"rms_over_eq1_where_met", Distribution(t.over_eq1)},
                              {"worse_than_eq1_where_met", t.worse_than_eq1}};
    summary["success"] = t.success;  // every junction met and the shape check passed
  }
  return summary;
}

// one line of the table: a distribution's median, p90, p99 and max
void PrintLine(const char* name, const std::vector<double>& v) {
  std::printf("  %-20s median %.3e  p90 %.3e  p99 %.3e  max %.3e\n", name, Percentile(v, 0.5), Percentile(v, 0.9),
              Percentile(v, 0.99), Percentile(v, 1));
}

// the --shape part of the table
void PrintShape(const Totals& t, const StudyOptions& o) {
  std::printf("  shape vs single (%d curves): rms <= 1.1 x single: %d; bound (best of %d starts) > 1.1 x single and rms <= 1.1 x bound: %d; neither: %d\n",
              t.solved, t.shape_single, o.shape_starts, t.shape_bound, t.shape_fail);
  PrintLine("rms / single rms", t.over_single);
  PrintLine("rms / bound rms", t.over_bound);
  PrintLine("plain scheme seconds", t.plain_secs);
  PrintLine("time / plain time", t.over_plain);
  std::printf("  time within 2 x plain: %d / %zu curves; sum of times / sum of plain times %.3f\n", t.within_2x,
              t.over_plain.size(), SumOverPlain(t));
  std::printf("  Eq. 1's junctions all met on %d curves; there the default is worse on %d\n", t.eq1_met, t.worse_than_eq1);
  PrintLine("rms / Eq. 1's rms", t.over_eq1);
  std::printf("  success (every junction met and the shape check passed): %d / %d = %.1f%%\n", t.success, o.curves,
              100.0 * t.success / o.curves);
}

void PrintTable(const Totals& t, const StudySetup& st, const StudyOptions& o, double wall) {
  const CurveGenerator& g = o.generator;
  const SchemeParams& params = st.params;
  std::printf("study: %d random degree-%d Bezier curves, seed %llu, method %s, k %d, %s (%d joints, modules of %d), %d jobs, %d threads per solve\n",
              o.curves, g.degree, static_cast<unsigned long long>(o.seed), ToString(params.method), params.fit.k,
              st.problem.scenario.model.c_str(), st.problem.chain.joints(), params.module_joints, st.jobs, params.threads);
  std::printf("  curves: arc length %.3g..%.3g (robot %.3g), max curvature <= %.3g (%d walks rejected)\n",
              Percentile(t.length, 0), Percentile(t.length, 1), st.robot_length, g.max_curvature, t.rejected);
  std::printf("  all junction constraints met (%.0e, %.0e rad): %d / %d = %.1f%%\n", kPosTol, kRotTol, t.met, o.curves,
              100 * (static_cast<double>(t.met) / o.curves));
  std::printf("  failure modes:");
  if (t.modes.empty()) std::printf(" none");
  for (const auto& [mode, count] : t.modes) std::printf(" [%s: %d]", mode.c_str(), count);
  std::printf("\n  module status:");
  for (const auto& [status, count] : t.module_status) std::printf(" %s %d", status.c_str(), count);
  std::printf("\n  non-finite results: %d, exceptions: %d\n", t.nonfinite, o.curves - t.solved);
  PrintLine("tip error", t.tip);
  PrintLine("tip angle (rad)", t.tip_angle);
  PrintLine("junction pos error", t.jpos);
  PrintLine("junction rot (rad)", t.jrot);
  PrintLine("shape rms", t.rms);
  PrintLine("solve seconds", t.secs);
  PrintLine("  surveys and choice", t.survey_secs);
  PrintLine("  module solves", t.solve_secs);
  PrintLine("main cpu share", t.main_share);
  PrintLine("largest module/mean", t.module_balance);
  if (o.shape_starts > 0) PrintShape(t, o);
  std::printf("  wall %.1f s (%.2f curves/s)\n", wall, o.curves / std::max(wall, 1e-9));
}

Json SettingsJson(const StudySetup& st, const StudyOptions& o) {
  const CurveGenerator& g = o.generator;
  const Scenario& s = st.problem.scenario;
  return {{"scenario", o.scenario},
          {"model", s.model},
          {"curves", o.curves},
          {"seed", o.seed},
          {"method", ToString(st.params.method)},
          {"k", st.params.fit.k},
          {"module_joints", st.params.module_joints},
          {"epsilon", st.params.epsilon},
          {"spacing", s.curve.spacing},
          {"jobs", st.jobs},
          {"threads", st.params.threads},
          {"robot_length", st.robot_length},
          {"generator",
           {{"degree", g.degree},
            {"min_length", g.min_length},
            {"max_length", g.max_length},
            {"max_turn_deg", g.max_turn_deg},
            {"step_spread", g.step_spread},
            {"max_curvature", g.max_curvature},
            {"planar", g.planar}}},
          {"tolerances", {{"position", kPosTol}, {"rotation_rad", kRotTol}}}};
}

// curve `i`'s entry of the JSON report
Json CurveJson(const Outcome& r, size_t i, bool shape) {
  Json c;
  c["index"] = static_cast<int>(i);
  Json cp = Json::array();
  for (const Eigen::Vector3d& q : r.curve.control) cp.push_back({q.x(), q.y(), q.z()});
  c["control_points"] = cp;
  c["length"] = r.curve.length;
  c["max_curvature"] = r.curve.max_curvature;
  c["all_met"] = r.all_met;
  if (!r.mode.empty()) c["mode"] = r.mode;
  if (!r.error.empty()) c["error"] = r.error;
  c["status"] = r.status;
  c["tip_error"] = Finite(r.tip_error);
  c["max_junction_pos_error"] = Finite(r.max_junction_pos);
  c["max_junction_rot_error"] = Finite(r.max_junction_rot);
  c["shape_rms"] = Finite(r.shape_rms);
  if (r.solved) {
    c["q"] = r.q;
    c["base"] = PoseJson(r.base);
    c["covered_length"] = Finite(r.covered);
  }
  if (shape && r.shape_error.empty() && r.solved) {
    c["single_q"] = r.single_q;
    c["single_base"] = PoseJson(r.single_base);
    c["single_covered_length"] = Finite(r.single_covered);
    c["bound_q"] = r.bound_q;
  }
  if (shape) {
    c["single_shape_rms"] = Finite(r.single_rms);
    c["plain_seconds"] = Finite(r.plain_seconds);
    c["bound_shape_rms"] = Finite(r.bound_rms);
    c["eq1_shape_rms"] = Finite(r.eq1_rms);
    c["eq1_all_met"] = r.eq1_met;
    c["shape_ok"] = r.shape_ok;
    if (!r.shape_error.empty()) c["shape_error"] = r.shape_error;
  }
  c["seconds"] = r.seconds;
  c["survey_seconds"] = r.survey_seconds;
  c["solve_seconds"] = r.solve_seconds;
  c["plan"] = r.plan;
  c["tests"] = r.tests;
  c["start_modules"] = r.start_modules;
  c["main_cpu_seconds"] = r.main_cpu;
  c["max_module_cpu_seconds"] = r.max_module_cpu;
  c["mean_module_cpu_seconds"] = r.mean_module_cpu;
  return c;
}

void WriteStudyJson(const StudySetup& st, const StudyOptions& o, const Json& summary, const std::vector<Outcome>& out) {
  Json j;
  j["settings"] = SettingsJson(st, o);
  j["summary"] = summary;
  Json curves = Json::array();
  for (size_t i = 0; i < out.size(); ++i) curves.push_back(CurveJson(out[i], i, o.shape_starts > 0));
  j["curves"] = curves;
  WriteFileAtomic(o.json, j.dump(1) + "\n");
  std::printf("  wrote %s\n", o.json.c_str());
}

}  // namespace

int StudyCommand(const StudyOptions& o) {
  CheckStudyOptions(o);
  if (o.reachable) return ReachableStudy(o);
  const StudySetup st = SetUpStudy(o);
  std::vector<Outcome> out = GenerateCurves(o, st.robot_length);
  const double wall = SolveCurves(st, o, &out);
  const Totals t = Aggregate(out, o.shape_starts > 0);
  const Json summary = SummaryJson(t, o, wall);
  PrintTable(t, st, o, wall);
  if (!o.json.empty()) WriteStudyJson(st, o, summary, out);
  return t.nonfinite > 0 || t.solved < o.curves ? kExitFailed : kExitOk;
}

}  // namespace hyperfit
