// `hyperfit study --reachable`: every comparison method on curves that robot configurations
// make (RobotMadeBackbone), so that the best shape is known: RMS 0.
#include <cmath>
#include <cstdio>
#include <iterator>
#include <memory>

#include "app/study_common.h"
#include "hyperfit/curve/robot_made.h"
#include "hyperfit/scheme/assemble.h"

namespace hyperfit {
namespace {

// the methods every curve is solved with, as configurations of the scheme: a new method is one
// more line here
struct ComparedMethod {
  const char* name;
  Method method;
  bool eq1_junctions;  // Eq. 1's junctions only (--junctions paper)
};
constexpr ComparedMethod kMethods[] = {
    {"modular", Method::kModular, false},
    {"modular-eq1", Method::kModular, true},
    {"paper", Method::kPaper, false},
    {"single", Method::kSingle, false},
    {"wholebody", Method::kWholeBody, false},
};
constexpr int kMethodCount = static_cast<int>(std::size(kMethods));

constexpr double kMadeTol = 1e-6;  // the generating configuration's shape RMS: beyond this the
                                   // generator is broken (its link ends are samples: ~1e-15)

SchemeParams ParamsOf(const ComparedMethod& m, SchemeParams p) {
  p.method = m.method;
  if (m.eq1_junctions) UseEquationOneJunctions(&p);
  return p;
}

// what one method made of one curve
struct MethodOutcome {
  bool solved = false;  // no exception
  std::string error;
  bool all_met = false;  // every controlled module met its end frame (SchemeResult::all_met)
  double rms = NAN, max = NAN, tip_error = NAN, seconds = NAN;
  std::vector<double> q;
  Pose base;
};

// one robot-made curve and what every method made of it
struct MadeCurve {
  int amplitude = 0;  // index into the amplitudes
  int index = 0;      // the curve's number at its amplitude
  RobotMadeCurve made;
  double made_rms = NAN;                // the generating configuration's shape RMS on the curve
  std::vector<MethodOutcome> outcomes;  // kMethods' order
};

// the curves, before any solve: curve i draws the same numbers at every amplitude (one
// generator per curve: independent of the job count)
std::vector<MadeCurve> MakeCurves(const StudyOptions& o, const StudySetup& st) {
  const Chain& chain = st.problem.chain;
  const double spacing = st.problem.scenario.curve.spacing;
  std::vector<MadeCurve> out;
  for (size_t a = 0; a < o.amplitudes_deg.size(); ++a) {
    for (int i = 0; i < o.curves; ++i) {
      std::seed_seq seq{static_cast<std::uint32_t>(o.seed), static_cast<std::uint32_t>(o.seed >> 32),
                        static_cast<std::uint32_t>(i)};
      std::mt19937_64 rng(seq);
      MadeCurve c;
      c.amplitude = static_cast<int>(a);
      c.index = i;
      const std::vector<double> q = RandomJoints(chain, o.amplitudes_deg[a] * kDeg, rng);
      c.made = RobotMadeBackbone(chain, chain.model_base(), q, spacing);
      const Backbone& curve = c.made.curve;
      c.made_rms = MeasureShape(chain, c.made.base, q.data(), curve, curve.length(), chain.joints(), false).rms;
      out.push_back(std::move(c));
    }
  }
  return out;
}

MethodOutcome SolveWith(Scheme& scheme, const Backbone& curve, const Pose& base) {
  MethodOutcome r;
  try {
    const SchemeResult res = scheme.Solve(curve, base);
    r.solved = true;
    r.all_met = res.all_met;
    r.rms = res.shape.rms;
    r.max = res.shape.max;
    r.tip_error = res.tip_error;
    r.seconds = res.seconds;
    r.q = res.q;
    r.base = res.base;
  } catch (const std::exception& e) {
    r.error = e.what();
  }
  return r;
}

// every curve with every method, on st.jobs threads; returns the wall time (s)
double SolveMadeCurves(const StudySetup& st, const StudyOptions& o, std::vector<MadeCurve>* curves) {
  auto make = [&] {
    std::vector<std::unique_ptr<Scheme>> schemes;
    for (const ComparedMethod& m : kMethods) schemes.push_back(std::make_unique<Scheme>(st.problem.chain, ParamsOf(m, st.params)));
    return schemes;
  };
  auto work = [&](std::vector<std::unique_ptr<Scheme>>& schemes, int i) {
    MadeCurve& c = (*curves)[i];
    const Backbone& curve = c.made.curve;
    // the study's base rule (the scenario's alignment at the curve's start)
    const Pose base = BuildBase(st.problem.scenario, curve, st.problem.chain.model_base());
    for (auto& scheme : schemes) c.outcomes.push_back(SolveWith(*scheme, curve, base));
  };
  return ForEachOnJobs(static_cast<int>(curves->size()), st.jobs, o.progress, make, work);
}

// one method at one amplitude, over its curves
struct Cell {
  std::vector<double> rms, max, tip, ms;  // of the solved curves
  int curves = 0, solved = 0, met = 0;
};

// cells[amplitude][method]
std::vector<std::vector<Cell>> Tabulate(const std::vector<MadeCurve>& curves, size_t amplitudes) {
  std::vector<std::vector<Cell>> cells(amplitudes, std::vector<Cell>(kMethodCount));
  for (const MadeCurve& c : curves) {
    for (int m = 0; m < kMethodCount; ++m) {
      Cell& cell = cells[c.amplitude][m];
      const MethodOutcome& r = c.outcomes[m];
      ++cell.curves;
      if (!r.solved) continue;
      ++cell.solved;
      cell.met += r.all_met ? 1 : 0;
      cell.rms.push_back(r.rms);
      cell.max.push_back(r.max);
      cell.tip.push_back(r.tip_error);
      cell.ms.push_back(1e3 * r.seconds);
    }
  }
  return cells;
}

double LargestMadeRms(const std::vector<MadeCurve>& curves) {
  double most = 0;
  for (const MadeCurve& c : curves) most = std::isfinite(c.made_rms) ? std::max(most, c.made_rms) : INFINITY;
  return most;
}

void PrintReachable(const StudySetup& st, const StudyOptions& o, const std::vector<MadeCurve>& curves,
                    const std::vector<std::vector<Cell>>& cells, double wall) {
  std::printf("study --reachable: %d robot-made curves per amplitude, seed %llu: uniform Catmull-Rom splines through the "
              "link ends of joint vectors uniform within +-amplitude, %s (%d joints, modules of %d), spacing %g, %d jobs\n",
              o.curves, static_cast<unsigned long long>(o.seed), st.problem.scenario.model.c_str(),
              st.problem.chain.joints(), st.params.module_joints, st.problem.scenario.curve.spacing, st.jobs);
  std::printf("generating configurations: largest shape RMS %.1e (the optimum is 0)\n\n", LargestMadeRms(curves));
  std::printf("| amplitude | method | median RMS | p90 RMS | worst RMS | all met | median solve ms |\n");
  std::printf("|---|---|---|---|---|---|---|\n");
  for (size_t a = 0; a < cells.size(); ++a) {
    for (int m = 0; m < kMethodCount; ++m) {
      const Cell& c = cells[a][m];
      std::printf("| %g° | %s | %.3f | %.3f | %.3f | %.0f %% | %.1f |\n", o.amplitudes_deg[a], kMethods[m].name,
                  Percentile(c.rms, 0.5), Percentile(c.rms, 0.9), Percentile(c.rms, 1), 100.0 * c.met / c.curves,
                  Percentile(c.ms, 0.5));
    }
  }
  std::printf("\nwall %.1f s\n", wall);
}

Json SummaryJson(const StudyOptions& o, const std::vector<std::vector<Cell>>& cells) {
  Json rows = Json::array();
  for (size_t a = 0; a < cells.size(); ++a) {
    for (int m = 0; m < kMethodCount; ++m) {
      const Cell& c = cells[a][m];
      rows.push_back({{"amplitude_deg", o.amplitudes_deg[a]},
                      {"method", kMethods[m].name},
                      {"curves", c.curves},
                      {"solved", c.solved},
                      {"all_met", c.met},
                      {"all_met_fraction", static_cast<double>(c.met) / c.curves},
                      {"shape_rms", Distribution(c.rms)},
                      {"shape_max", Distribution(c.max)},
                      {"tip_error", Distribution(c.tip)},
                      {"solve_ms", Distribution(c.ms)}});
    }
  }
  return rows;
}

Json MethodJson(const MethodOutcome& r) {
  Json j{{"all_met", r.all_met},
         {"shape_rms", Finite(r.rms)},
         {"shape_max", Finite(r.max)},
         {"tip_error", Finite(r.tip_error)},
         {"seconds", Finite(r.seconds)}};
  if (!r.solved) j["error"] = r.error;
  if (r.solved) {
    j["q"] = r.q;
    j["base"] = PoseJson(r.base);
  }
  return j;
}

Json CurveJson(const StudyOptions& o, const MadeCurve& c) {
  Json ends = Json::array();
  for (const Eigen::Vector3d& e : c.made.ends) ends.push_back({e.x(), e.y(), e.z()});
  Json methods;
  for (int m = 0; m < kMethodCount; ++m) methods[kMethods[m].name] = MethodJson(c.outcomes[m]);
  return {{"amplitude_deg", o.amplitudes_deg[c.amplitude]},
          {"index", c.index},
          {"q", c.made.q},
          {"base", PoseJson(c.made.base)},
          {"link_ends", ends},
          {"length", c.made.curve.length()},
          {"points", c.made.curve.size()},
          {"generator_shape_rms", Finite(c.made_rms)},
          {"methods", methods}};
}

void WriteReachableJson(const StudySetup& st, const StudyOptions& o, const std::vector<MadeCurve>& curves,
                        const Json& summary, double wall) {
  Json names = Json::array();
  for (const ComparedMethod& m : kMethods) names.push_back(m.name);
  Json settings{{"scenario", o.scenario},          {"model", st.problem.scenario.model},
                {"seed", o.seed},                  {"curves", o.curves},
                {"amplitudes_deg", o.amplitudes_deg}, {"methods", names},
                {"spline", "catmull-rom uniform"}, {"spacing", st.problem.scenario.curve.spacing},
                {"k", st.params.fit.k},            {"module_joints", st.params.module_joints},
                {"jobs", st.jobs},                 {"threads", st.params.threads},
                {"robot_length", st.robot_length}, {"wall_seconds", wall}};
  Json all = Json::array();
  for (const MadeCurve& c : curves) all.push_back(CurveJson(o, c));
  const Json j{{"settings", settings}, {"summary", summary}, {"curves", all}};
  WriteFileAtomic(o.json, j.dump(1) + "\n");
  std::printf("wrote %s\n", o.json.c_str());
}

}  // namespace

void CheckReachableOptions(const StudyOptions& o) {
  if (!o.method.empty()) throw BadInput("--method: --reachable solves with every method; drop --method");
  if (!o.junctions.empty()) throw BadInput("--junctions: --reachable solves with both junction rules; drop --junctions");
  if (o.shape_starts > 0) throw BadInput("--shape: not with --reachable (its optimum is known: shape RMS 0)");
  if (o.amplitudes_deg.empty()) throw BadInput("--amplitudes: at least one amplitude");
  for (double a : o.amplitudes_deg)
    if (!(a > 0 && a <= 90)) {
      char text[64];
      std::snprintf(text, sizeof text, "%g", a);
      throw BadInput(std::string("--amplitudes: ") + text + " out of range (0, 90]");
    }
}

int ReachableStudy(const StudyOptions& o) {
  const StudySetup st = SetUpStudy(o);
  std::vector<MadeCurve> curves = MakeCurves(o, st);
  const double wall = SolveMadeCurves(st, o, &curves);
  const std::vector<std::vector<Cell>> cells = Tabulate(curves, o.amplitudes_deg.size());
  PrintReachable(st, o, curves, cells, wall);
  if (!o.json.empty()) WriteReachableJson(st, o, curves, SummaryJson(o, cells), wall);
  bool ok = LargestMadeRms(curves) < kMadeTol;
  for (const std::vector<Cell>& row : cells)
    for (const Cell& c : row) ok = ok && c.solved == c.curves;
  return ok ? kExitOk : kExitFailed;
}

}  // namespace hyperfit
