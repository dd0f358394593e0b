// Tests of hyperfit_sim: simulation, tracking logs, summaries, renders, comparison of runs.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hyperfit/io/report.h"
#include "hyperfit/io/scenario.h"
#include "hyperfit/model/mujoco_util.h"
#include "hyperfit/scheme/scheme.h"
#include "hyperfit/sim/compare.h"
#include "hyperfit/sim/run.h"
#include "hyperfit/sim/simulation.h"
#include "test_util.h"
#ifdef HYPERFIT_SIM_HAVE_RENDER
#include "hyperfit/render/image.h"
#endif

#ifndef HYPERFIT_SOURCE_DIR
#error "HYPERFIT_SOURCE_DIR must name the source tree (models/, scenarios/)"
#endif

// Mesa's OSMesa keeps a small record per context for the life of the process: not ours.
extern "C" const char* __lsan_default_suppressions() { return "leak:libOSMesa.so\n"; }

namespace hyperfit {
namespace {

namespace fs = std::filesystem;

const std::string kSource = HYPERFIT_SOURCE_DIR;

std::string ReadText(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream f(path);
  f << text;
  ASSERT_TRUE(f.good()) << path;
}

using test::TempDir;

// The paper's 2-D curve on the generated 24-joint snake; `sim` and `render` YAML blocks vary.
std::string ScenarioYaml(const std::string& name, const std::string& model, const std::string& sim,
                         const std::string& render) {
  return "name: " + name + "\nmodel: " + model +
         "\ncurve:\n  type: bezier\n"
         "  control_points: [[0, 0, 0], [8, 6, 0], [12, 0, 0], [12, -6, 0], [4, -12, 0], [4, -18, 0], [12, -24, 0]]\n"
         "  spacing: 0.02\n"
         "base:\n  align: tangent\n"
         "scheme:\n  method: modular\n  module_joints: 8\n  epsilon: 0.05\n  k: 2\n"
         "  grid: {min_deg: -70, max_deg: 70, step_deg: 5}\n  threads: 1\n"
         "sim:\n" + sim + "render:\n" + render;
}

const char* kSmallRender =
    "  width: 160\n  height: 120\n  fps: 2\n  lookat: [8, -11, 0]\n  distance: 40\n  azimuth: 90\n"
    "  elevation: -89.9\n  video: false\n";

// What `hyperfit run` does before simulating (cf. LoadProblem / SolveProblem in app/).
struct Solved {
  Scenario s;
  MjModelPtr model;
  Chain chain;
  Backbone curve;
  std::unique_ptr<Scheme> scheme;
  SchemeResult result;
};

Solved LoadAndSolve(const std::string& scenario_path) {
  Solved p;
  p.s = LoadScenario(scenario_path);
  p.model = LoadModel(p.s.model);
  p.chain = Chain::FromModel(p.model.get(), p.s.model);
  p.curve = BuildCurve(p.s);
  const Pose base = BuildBase(p.s, p.curve, p.chain.model_base());
  p.scheme = std::make_unique<Scheme>(p.chain, p.s.scheme);
  p.result = p.scheme->Solve(p.curve, base);
  return p;
}

RunOutcome RunIt(Solved& p, const std::string& out, bool render) {
  RunOptions o;
  o.out_dir = out;
  o.render = render;
  return RunScenario(p.s, p.model.get(), p.chain, p.curve, p.result, p.scheme.get(), o);
}

double Final(const RunOutcome& r, const std::string& col) { return r.summary["final"][col].get<double>(); }

// The paths of the values in a summary that are measured against the clock (they change from
// run to run, so they belong in timing.json): timings, CPU seconds, solve times, overruns.
void WallTimeKeys(const Json& j, const std::string& path, std::vector<std::string>* out) {
  if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i) WallTimeKeys(j[i], path + "[" + std::to_string(i) + "]", out);
    return;
  }
  if (!j.is_object()) return;
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& k = it.key();
    // (period_seconds and tracking_lag.seconds are simulated time, fault "time"s too)
    const bool wall = k == "timings" || k == "overruns" || k == "overrun" || (k == "time" && it->is_object()) ||
                      (k.find("seconds") != std::string::npos && k != "period_seconds" && k != "seconds");
    if (wall)
      out->push_back(path + "." + k);
    else
      WallTimeKeys(*it, path + "." + k, out);
  }
}
std::vector<std::string> WallTimeKeys(const Json& j) {
  std::vector<std::string> out;
  WallTimeKeys(j, "", &out);
  return out;
}

// A scenario `name` in `tmp` with the given sim duration, move time and one fault (YAML flow
// mapping), solved and run without rendering into tmp/out.
struct FaultRun {
  Solved p;
  RunOutcome r;
};
FaultRun RunWithFault(const TempDir& tmp, const std::string& name, const std::string& duration,
                      const std::string& move_time, const std::string& fault) {
  const std::string path = tmp / (name + ".yaml");
  WriteText(path, ScenarioYaml(name, kSource + "/models/scene.xml",
                               "  duration: " + duration + "\n  move_time: " + move_time +
                                   "\n  log_every: 10\n  faults: [" + fault + "]\n",
                               kSmallRender));
  FaultRun f{LoadAndSolve(path), {}};
  f.r = RunIt(f.p, tmp / "out", false);
  return f;
}

// the log columns docs/usage.md lists, for a robot of `modules` modules: spelled out here, and
// the joints named by MuJoCo's own model (its hinges in model order), not by the chain
std::vector<std::string> DocumentedColumns(int modules, const mjModel* m) {
  std::vector<std::string> c{"time", "tip_error", "tip_goal_error"};
  for (int j = 1; j <= modules; ++j)
    for (const char* end : {"_error", "_goal_error"}) c.push_back("junction" + std::to_string(j) + end);
  c.insert(c.end(), {"shape_rms", "shape_max", "max_joint_error", "max_actuator_force", "failed_modules"});
  std::vector<std::string> hinges;
  for (int i = 0; i < m->njnt; ++i)
    if (m->jnt_type[i] == mjJNT_HINGE) hinges.push_back(mj_id2name(m, mjOBJ_JOINT, i));
  for (const std::string what : {"target_", "qpos_", "force_"})
    for (const std::string& h : hinges) c.push_back(what + h);
  return c;
}

// The log has the documented columns, and its joint columns are the servos' commands, the
// joint angles and the actuator forces: at the end of a static run the commands are the solve's
// q and the joints are there.
TEST(SimulationTest, ColumnsAreAsDocumentedWithEveryJoint) {
  TempDir tmp;
  Solved p = LoadAndSolve(kSource + "/scenarios/paper_2d.yaml");
  const RunOutcome r = RunIt(p, tmp / "out", false);
  ASSERT_EQ(r.log.columns, DocumentedColumns(3, p.model.get()));
  EXPECT_EQ(r.log.columns[14 + 24], "qpos_j1");
  const std::vector<double>& last = r.log.rows.back();
  for (int i = 0; i < 24; ++i) {
    const std::string j = p.chain.joint_name(i);
    EXPECT_EQ(last[r.log.Column("target_" + j)], p.result.q[i]) << j;
    EXPECT_NEAR(last[r.log.Column("qpos_" + j)], p.result.q[i], 1e-6) << j;
    EXPECT_TRUE(std::isfinite(last[r.log.Column("force_" + j)])) << j;
  }
  // mid-move the servos push: some joint's force is well away from zero
  double f = 0;
  for (int i = 0; i < 24; ++i) f = std::max(f, std::abs(r.log.rows[r.log.rows.size() / 6][r.log.Column("force_" + p.chain.joint_name(i))]));
  EXPECT_GT(f, 1.0);
}

TEST(SimulationTest, MinimumJerkIsSmoothAndClamped) {
  EXPECT_DOUBLE_EQ(MinimumJerk(-1), 0);
  EXPECT_DOUBLE_EQ(MinimumJerk(0), 0);
  EXPECT_DOUBLE_EQ(MinimumJerk(0.5), 0.5);
  EXPECT_DOUBLE_EQ(MinimumJerk(1), 1);
  EXPECT_DOUBLE_EQ(MinimumJerk(2), 1);
  const double h = 1e-6;  // zero slope at both ends
  EXPECT_NEAR((MinimumJerk(h) - MinimumJerk(0)) / h, 0, 1e-6);
  EXPECT_NEAR((MinimumJerk(1) - MinimumJerk(1 - h)) / h, 0, 1e-6);
}

// Two runs of one scenario, each solved afresh on all cores, write the same summary.json byte
// for byte (the wall times differ, in timing.json).
TEST(RunTest, SummaryIsTheSameRunAfterRun) {
  TempDir tmp;
  std::string yaml =
      ScenarioYaml("twice", kSource + "/models/scene.xml", "  duration: 1.5\n  move_time: 0.5\n", kSmallRender);
  yaml.replace(yaml.find("threads: 1"), 10, "threads: 0");
  WriteText(tmp / "twice.yaml", yaml);
  std::string summary[2], timing[2];
  for (int k = 0; k < 2; ++k) {
    Solved p = LoadAndSolve(tmp / "twice.yaml");
    const std::string out = tmp / ("out" + std::to_string(k));
    const RunOutcome r = RunIt(p, out, false);
    ASSERT_FALSE(r.diverged) << r.log.divergence;
    summary[k] = ReadText(out + "/summary.json");
    timing[k] = ReadText(out + "/timing.json");
  }
  ASSERT_FALSE(summary[0].empty());
  EXPECT_EQ(summary[0], summary[1]);
  EXPECT_EQ(WallTimeKeys(Json::parse(summary[0])), std::vector<std::string>{});
  EXPECT_FALSE(timing[0].empty());
  EXPECT_TRUE(Json::parse(timing[0])["timings"]["simulate_seconds"].is_number());
}

// A short paper-2D run end to end: log, summary, renders, and compare.
TEST(RunTest, Paper2dEndToEnd) {
  TempDir tmp;
  // The generated servos leave a lightly damped whole-body mode: ~3 s after the move the tip
  // is well within 1e-3 of the kinematic solution.
  WriteText(tmp / "short.yaml",
            ScenarioYaml("short", kSource + "/models/scene.xml", "  duration: 4.5\n  move_time: 1.5\n", kSmallRender));
  Solved p = LoadAndSolve(tmp / "short.yaml");
  const std::string out = tmp / "out";
  const RunOutcome r = RunIt(p, out, true);
  ASSERT_FALSE(r.diverged) << r.log.divergence;
  EXPECT_EQ(r.summary["status"], "ok");

  // log.csv: exactly the documented columns
  std::ifstream log(out + "/log.csv");
  std::string header;
  std::getline(log, header);
  std::string want;
  for (const std::string& c : DocumentedColumns(3, p.model.get())) want += (want.empty() ? "" : ",") + c;
  EXPECT_EQ(header, want);
  const CsvTable t = ReadCsvTable(out + "/log.csv");
  ASSERT_GT(t.rows.size(), 10u);
  EXPECT_NEAR(t.rows.back()[0], 4.5, 1e-9);

  EXPECT_LE(Final(r, "tip_error"), 1e-3);
  EXPECT_NEAR(Final(r, "tip_goal_error"), p.result.tip_error, 1e-3);
  for (int j = 1; j <= 3; ++j) EXPECT_LE(Final(r, "junction" + std::to_string(j) + "_error"), 1e-3) << j;
  EXPECT_LE(Final(r, "max_joint_error"), 1e-3);
  EXPECT_TRUE(r.summary["settling_time"].is_number());
  EXPECT_EQ(r.summary["warnings"]["BADQACC"], 0);
  EXPECT_FALSE(fs::exists(out + "/summary.json.tmp"));
  // the wall and CPU times are in timing.json, none in the summary
  EXPECT_EQ(WallTimeKeys(r.summary), std::vector<std::string>{});
  EXPECT_EQ(Json::parse(ReadText(out + "/summary.json")), r.summary);
  ASSERT_TRUE(fs::exists(out + "/timing.json"));
  EXPECT_EQ(Json::parse(ReadText(out + "/timing.json")), r.timing);
  EXPECT_EQ(r.timing["scenario"], "short");
  EXPECT_TRUE(r.timing["timings"]["solve_seconds"].is_number());
  EXPECT_TRUE(r.timing["timings"]["simulate_seconds"].is_number());
  EXPECT_TRUE(r.timing["timings"]["render_seconds"].is_number());
  EXPECT_TRUE(r.timing["solver"]["time"]["total"].is_number());
  EXPECT_TRUE(r.timing["solver"]["load"]["main"]["cpu_seconds"].is_number());
  EXPECT_EQ(r.timing["solver"]["load"]["modules"].size(), r.summary["solver"]["load"]["modules"].size());
  EXPECT_TRUE(r.summary["solver"]["load"]["main"]["evaluations"].is_number());
  for (const auto& e : fs::directory_iterator(out))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();

  if (RenderAvailable()) {
#ifdef HYPERFIT_SIM_HAVE_RENDER
    ASSERT_TRUE(fs::exists(out + "/final.png"));
    // the still: top and side views at the model's offscreen size (scene.xml: 1280 x 960), the
    // robot dark on white, the desired curve red, the legend band along the bottom
    const Image img = ReadPng(out + "/final.png");
    EXPECT_EQ(img.width, 1280);
    EXPECT_EQ(img.height, 960);
    EXPECT_GT(img.Variance(), 20.0);
    long white = 0, navy = 0, red = 0;
    for (size_t i = 0; i + 2 < img.rgb.size(); i += 3) {
      const int r = img.rgb[i], g = img.rgb[i + 1], b = img.rgb[i + 2];
      white += r > 245 && g > 245 && b > 245;
      navy += r < 40 && g < 70 && b > 90 && b < 170;
      red += r > 180 && g < 50 && b < 50;
    }
    const long pixels = 1280L * 960;
    EXPECT_GT(white, pixels / 3);  // a light background: no floor, no shadow
    EXPECT_GT(navy, 500);          // dark links
    EXPECT_GT(red, 500);           // the curve
    long band = 0, ink = 0;
    for (int y = 960 - 30; y < 960; ++y)
      for (int x = 0; x < 1280; ++x) {
        const unsigned char* p = &img.rgb[3 * (static_cast<size_t>(y) * 1280 + x)];
        band += p[0] > 230 && p[0] < 245 && p[0] == p[1] && p[1] == p[2];
        ink += p[0] < 80 && p[1] < 80 && p[2] < 80;
      }
    EXPECT_GT(band, 1280L * 30 / 2);  // the legend's grey band
    EXPECT_GT(ink, 100);              // with text and the scale bar in it
    ASSERT_TRUE(fs::exists(out + "/errors.png"));
    const Image plot = ReadPng(out + "/errors.png");  // scripts/plot_log.py's size
    EXPECT_EQ(plot.width, 1200);
    EXPECT_EQ(plot.height, 700);
    EXPECT_TRUE(r.summary["outputs"]["errors_plot"].is_string());
    EXPECT_EQ(r.frames, 10);  // t = 0, 0.5, ..., 4.5
    EXPECT_TRUE(fs::exists(out + "/frames/frame_00000.png"));
    EXPECT_TRUE(fs::exists(out + "/frames/frame_00009.png"));
    EXPECT_FALSE(fs::exists(out + "/video.mp4"));  // render.video: false
#endif
  }

  // compare: a summary and a log with themselves pass, a perturbed copy fails
  std::ostringstream sink;
  EXPECT_EQ(CompareFiles(out + "/summary.json", out + "/summary.json", 1e-9, "", sink), 0);
  EXPECT_EQ(CompareFiles(out + "/log.csv", out + "/log.csv", 0, "", sink), 0);
  Json j = Json::parse(ReadText(out + "/summary.json"));
  j["timings"]["simulate_seconds"] = 1e6;  // timings are ignored
  WriteText(tmp / "timing.json", j.dump(2));
  EXPECT_EQ(CompareFiles(out + "/summary.json", tmp / "timing.json", 1e-9, "", sink), 0);
  j["final"]["tip_error"] = j["final"]["tip_error"].get<double>() + 1e-3;
  WriteText(tmp / "perturbed.json", j.dump(2));
  EXPECT_EQ(CompareFiles(out + "/summary.json", tmp / "perturbed.json", 1e-6, "", sink), 1);
  EXPECT_EQ(CompareFiles(out + "/summary.json", tmp / "perturbed.json", 1e-2, "", sink), 0);
  std::string csv = ReadText(out + "/log.csv");
  csv.replace(csv.rfind(',') + 1, std::string::npos, "12345\n");  // last max_actuator_force
  WriteText(tmp / "perturbed.csv", csv);
  std::ostringstream table;
  EXPECT_EQ(CompareFiles(out + "/log.csv", tmp / "perturbed.csv", 1e-6, "", table), 1);
  EXPECT_NE(table.str().find("max_actuator_force"), std::string::npos);
  EXPECT_THROW(CompareFiles(out + "/log.csv", out + "/summary.json", 1e-6, "", sink), CompareInputError);
  EXPECT_THROW(CompareFiles(out + "/log.csv", tmp / "missing.csv", 1e-6, "", sink), CompareInputError);
  // --plot: both logs overlaid by scripts/plot_log.py
  EXPECT_EQ(CompareFiles(out + "/log.csv", tmp / "perturbed.csv", 1e-6, tmp / "cmp.png", sink), 1);
  ASSERT_TRUE(fs::exists(tmp / "cmp.png"));
#ifdef HYPERFIT_SIM_HAVE_RENDER
  const Image cmp = ReadPng(tmp / "cmp.png");
  EXPECT_EQ(cmp.width, 1200);
  EXPECT_EQ(cmp.height, 700);
  EXPECT_GT(cmp.Variance(), 20.0);
#endif
  EXPECT_THROW(CompareFiles(out + "/log.csv", tmp / "perturbed.csv", 1e-6, tmp / "no/such/dir/cmp.png", sink),
               std::runtime_error);

  // a second run without rendering replaces the folder's outputs (no stale frames)
  const RunOutcome r2 = RunIt(p, out, false);
  EXPECT_FALSE(fs::exists(out + "/frames"));
  EXPECT_FALSE(fs::exists(out + "/final.png"));
  EXPECT_EQ(CompareFiles(out + "/log.csv", tmp / "perturbed.csv", 1e-6, "", sink), 1);
  EXPECT_DOUBLE_EQ(Final(r2, "tip_error"), Final(r, "tip_error"));  // rendering does not disturb the run
}

TEST(RunTest, GravityCompensationHelps) {
  TempDir tmp;
  double tip[2];
  for (int comp = 0; comp < 2; ++comp) {
    const std::string sim = std::string("  duration: 3.0\n  move_time: 1.5\n  gravity: true\n") +
                            "  gravity_compensation: " + (comp ? "true" : "false") + "\n";
    const std::string path = tmp / ("g" + std::to_string(comp) + ".yaml");
    WriteText(path, ScenarioYaml("g", kSource + "/models/scene.xml", sim, kSmallRender));
    Solved p = LoadAndSolve(path);
    const RunOutcome r = RunIt(p, tmp / ("out" + std::to_string(comp)), false);
    ASSERT_FALSE(r.diverged);
    tip[comp] = Final(r, "tip_error");
  }
  EXPECT_GT(tip[0], 2 * tip[1]) << "without " << tip[0] << " with " << tip[1];
}

TEST(RunTest, TipTargetIsReached) {
  TempDir tmp;
  WriteText(tmp / "a.yaml", ScenarioYaml("a", kSource + "/models/scene.xml", "  duration: 1.0\n  move_time: 0.5\n", kSmallRender));
  Solved p0 = LoadAndSolve(tmp / "a.yaml");
  ChainData cd(p0.chain);
  ForwardKinematics(p0.chain, p0.result.base, p0.result.q.data(), &cd);
  const Eigen::Vector3d target = cd.frames.back().p + Eigen::Vector3d(-0.4, 0.3, 0.0);
  char sim[256];
  std::snprintf(sim, sizeof sim,
                "  duration: 6.0\n  move_time: 1.5\n  tip_targets:\n    - {time: 2.0, pos: [%.9g, %.9g, %.9g]}\n",
                target.x(), target.y(), target.z());
  WriteText(tmp / "b.yaml", ScenarioYaml("b", kSource + "/models/scene.xml", sim, kSmallRender));
  Solved p = LoadAndSolve(tmp / "b.yaml");
  const RunOutcome r = RunIt(p, tmp / "out", false);
  ASSERT_FALSE(r.diverged);
  ASSERT_EQ(r.log.tip_moves.size(), 1u);
  EXPECT_NEAR(r.log.tip_moves[0].time, 2.0, 1e-9);
  EXPECT_LT(r.log.tip_moves[0].kinematic_tip_error, 1e-6);
  EXPECT_LE(Final(r, "tip_goal_error"), 1e-2);
  EXPECT_EQ(r.summary["tip_moves"].size(), 1u);
}

// A model whose servos are far too stiff for its explicit time step blows up.
TEST(RunTest, DivergenceIsReported) {
  TempDir tmp;
  std::string xml = ReadText(kSource + "/models/snake24.xml");
  ASSERT_FALSE(xml.empty());
  const size_t a = xml.find("<option"), b = xml.find("/>", a);
  ASSERT_NE(a, std::string::npos);
  ASSERT_NE(b, std::string::npos);
  // a step 6x past the servos' stability limit (2 / (2 pi 6 Hz)), their damping removed
  xml.replace(a, b + 2 - a, "<option timestep=\"0.3\" integrator=\"Euler\"/>");
  for (size_t d = xml.find(" damping=\""); d != std::string::npos; d = xml.find(" damping=\"", d))
    xml.erase(d, xml.find('"', d + 10) + 1 - d);
  WriteText(tmp / "stiff.xml", xml);
  WriteText(tmp / "d.yaml", ScenarioYaml("d", tmp / "stiff.xml", "  duration: 2.0\n  move_time: 1.0\n  log_every: 1\n", kSmallRender));
  Solved p = LoadAndSolve(tmp / "d.yaml");
  const RunOutcome r = RunIt(p, tmp / "out", false);
  EXPECT_TRUE(r.diverged);
  EXPECT_FALSE(r.log.divergence.empty());
  EXPECT_LT(r.log.sim_time, 2.0);
  const Json s = Json::parse(ReadText(tmp / "out/summary.json"));
  EXPECT_EQ(s["status"], "diverged");
  EXPECT_TRUE(s["settling_time"].is_null());
  const CsvTable t = ReadCsvTable(tmp / "out/log.csv");  // the log so far is kept
  EXPECT_GE(t.rows.size(), 1u);
  for (const auto& row : t.rows)
    for (double v : row) EXPECT_TRUE(std::isfinite(v));
}

// A module controller that throws during the run: the main controller keeps the module's
// previous target, the log and the summary say so, the simulation goes on to the end.
TEST(FaultTest, ControllerFaultKeepsThePreviousTargetAndTheRunGoesOn) {
  TempDir tmp;
  FaultRun f = RunWithFault(tmp, "f", "2.0", "0.5", "{time: 0.6, kind: controller, module: 2}");
  Solved& p = f.p;
  const RunOutcome& r = f.r;
  EXPECT_FALSE(r.diverged);
  EXPECT_NEAR(r.log.sim_time, 2.0, 1e-9);  // the simulation continued
  ASSERT_EQ(r.log.faults.size(), 1u);
  EXPECT_EQ(r.log.faults[0].status, "failed");
  EXPECT_NE(r.log.faults[0].message.find("injected"), std::string::npos);
  EXPECT_NEAR(r.log.faults[0].time, 0.6, 1e-9);
  EXPECT_EQ(r.log.failed_modules, std::vector<int>{2});
  // the log flags it from the fault on
  const int col = r.log.Column("failed_modules");
  ASSERT_GE(col, 0);
  for (const auto& row : r.log.rows) EXPECT_EQ(row[col], row[0] < 0.6 + 1e-9 ? 0.0 : 1.0) << "t = " << row[0];
  // the others may move (the main controller re-solved around the frozen module); the robot
  // settles on the new targets
  EXPECT_LT(Final(r, "max_joint_error"), 1e-2);
  // module 2 kept exactly the target it had
  Simulation sim(p.model.get(), p.chain, p.curve, p.result, p.s.sim, 8, p.scheme.get());
  sim.Run();
  for (int i = 8; i < 16; ++i) EXPECT_EQ(sim.final_targets()[i], p.result.q[i]) << "joint " << i;
  const Json s = Json::parse(ReadText(tmp / "out/summary.json"));
  EXPECT_EQ(s["status"], "ok");
  ASSERT_EQ(s["faults"].size(), 1u);
  EXPECT_EQ(s["faults"][0]["module"], 2);
  EXPECT_EQ(s["faults"][0]["status"], "failed");
  EXPECT_EQ(s["failed_modules"], Json::array({2}));
  const CsvTable t = ReadCsvTable(tmp / "out/log.csv");
  EXPECT_EQ(t.rows.size(), r.log.rows.size());
}

// NaN actuator commands: MuJoCo's BADCTRL warning is counted and reported, not unseen.
TEST(FaultTest, NanCommandsAreAWarningInTheSummary) {
  TempDir tmp;
  FaultRun f = RunWithFault(tmp, "w", "0.5", "0.2", "{time: 0.3, kind: nan_ctrl, module: 1}");
  const RunOutcome& r = f.r;
  const Json s = Json::parse(ReadText(tmp / "out/summary.json"));
  EXPECT_GE(s["warnings"]["BADCTRL"].get<int>(), 1) << s["warnings"].dump();
  EXPECT_GE(s["warnings"]["reported"].get<int>(), 1) << s["warnings"].dump();
  for (const auto& row : r.log.rows)
    for (double v : row) EXPECT_TRUE(std::isfinite(v));
}

// A non-finite state: the run stops at once, keeps its log up to there, says "diverged".
TEST(FaultTest, NanStateStopsTheRunAndKeepsTheLog) {
  TempDir tmp;
  FaultRun f = RunWithFault(tmp, "n", "1.0", "0.5", "{time: 0.4, kind: nan_state, module: 3}");
  const RunOutcome& r = f.r;
  EXPECT_TRUE(r.diverged);
  EXPECT_NE(r.log.divergence.find("BADQVEL"), std::string::npos) << r.log.divergence;
  const Json s = Json::parse(ReadText(tmp / "out/summary.json"));
  const double dt = s["sim"]["timestep"].get<double>();
  EXPECT_NEAR(r.log.sim_time, 0.4 + dt, 1e-6);  // the step after the fault
  EXPECT_EQ(s["status"], "diverged");
  EXPECT_GE(s["warnings"]["BADQVEL"].get<int>(), 1);
  const CsvTable t = ReadCsvTable(tmp / "out/log.csv");
  // every 10th step up to the fault: t = 0, 10 dt, ..., 0.4
  ASSERT_EQ(t.rows.size(), static_cast<size_t>(std::lround(0.4 / (10 * dt))) + 1);
  EXPECT_NEAR(t.rows.back()[0], 0.4, 1e-9);
  for (const auto& row : t.rows)
    for (double v : row) EXPECT_TRUE(std::isfinite(v));
}

TEST(RunTest, UnwritableOutputIsAClearErrorAndLeavesNothing) {
  TempDir tmp;
  WriteText(tmp / "s.yaml", ScenarioYaml("s", kSource + "/models/scene.xml", "  duration: 0.5\n  move_time: 0.2\n", kSmallRender));
  Solved p = LoadAndSolve(tmp / "s.yaml");
  WriteText(tmp / "file", "x");
  const std::string out = tmp / "file/out";  // below a regular file: cannot be created
  try {
    RunIt(p, out, false);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(out), std::string::npos) << e.what();
  }
  EXPECT_EQ(ReadText(tmp / "file"), "x");

  // a failure after the folder was made (a frame larger than the model's offscreen buffer)
  // leaves the folder as it was: empty
  if (RenderAvailable()) {
    p.s.render.width = 4096;
    p.s.render.height = 4096;
    const std::string out2 = tmp / "out2";
    EXPECT_THROW(RunIt(p, out2, true), std::runtime_error);
    ASSERT_TRUE(fs::is_directory(out2));
    EXPECT_TRUE(fs::is_empty(out2));
  }
}


// ---- the shipped scenarios (scenarios/*.yaml) and their committed renders/<name>/ ----

// the shipped scenarios whose curve stands still (moving: false) or moves
std::vector<std::string> ShippedScenarios(bool moving = false) {
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(kSource + "/scenarios"))
    if (e.path().extension() == ".yaml" && LoadScenario(e.path().string()).motion.type.empty() != moving)
      names.push_back(e.path().stem().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string ShippedPath(const std::string& name) { return kSource + "/scenarios/" + name + ".yaml"; }

class ShippedScenario : public ::testing::TestWithParam<std::string> {};

// Each shipped scenario runs (without rendering) to a log with the documented columns, its
// actuators track the kinematic solution, and its summary matches the committed one.
TEST_P(ShippedScenario, RunsTracksAndMatchesItsCommittedSummary) {
  const std::string name = GetParam();
  TempDir tmp;
  Solved p = LoadAndSolve(ShippedPath(name));
  EXPECT_EQ(p.s.name, name);
  const RunOutcome r = RunIt(p, tmp / "out", false);
  ASSERT_FALSE(r.diverged) << r.log.divergence;
  const CsvTable t = ReadCsvTable(tmp / "out/log.csv");
  EXPECT_EQ(t.columns, DocumentedColumns(p.chain.joints() / p.s.scheme.module_joints, p.model.get()));
  ASSERT_FALSE(t.rows.empty());
  EXPECT_NEAR(t.rows.back()[0], p.s.sim.duration, 1e-9);

  const bool sags = p.s.sim.gravity && !p.s.sim.gravity_compensation;
  if (!sags) {
    EXPECT_LE(Final(r, "tip_error"), 1e-3);
    for (int j = 1; j <= p.chain.joints() / p.s.scheme.module_joints; ++j)
      EXPECT_LE(Final(r, "junction" + std::to_string(j) + "_error"), 1e-3) << "junction " << j;
    EXPECT_TRUE(r.summary["settling_time"].is_number());
    // the task: the simulated tip is as far from the desired end point as the solver's tip
    if (p.s.sim.tip_targets.empty()) {
      EXPECT_NEAR(Final(r, "tip_goal_error"), p.result.tip_error, 1e-3);
    }
  }

  // the committed stills and summary (scripts/run.sh regenerates them); the summary holds no
  // wall times (timing.json, not committed, does): a rerun leaves the repository unchanged
  const std::string committed = kSource + "/renders/" + name;
  ASSERT_TRUE(fs::exists(committed + "/summary.json")) << "run scripts/run.sh " << name;
  EXPECT_EQ(WallTimeKeys(r.summary), std::vector<std::string>{});
  EXPECT_EQ(WallTimeKeys(Json::parse(ReadText(committed + "/summary.json"))), std::vector<std::string>{})
      << "the committed summary has wall times (scripts/run.sh " << name << ")";
  std::ostringstream table;
  EXPECT_EQ(CompareFiles(committed + "/summary.json", tmp / "out/summary.json", 1e-6, "", table), 0)
      << "the committed summary is out of date (scripts/run.sh " << name << "):\n" << table.str();
#ifdef HYPERFIT_SIM_HAVE_RENDER
  for (const char* png : {"final.png", "errors.png"}) {
    ASSERT_TRUE(fs::exists(committed + "/" + png)) << png;
    EXPECT_GT(ReadPng(committed + "/" + png).Variance(), 20.0) << png;
  }
  // the figure-grade still (top and side views, legend) at the model's offscreen size, at most
  // 1280 x 960
  const Image still = ReadPng(committed + "/final.png");
  EXPECT_EQ(still.width, std::min(1280, p.model->vis.global.offwidth));
  EXPECT_EQ(still.height, std::min(960, p.model->vis.global.offheight));
#endif
}

INSTANTIATE_TEST_SUITE_P(Scenarios, ShippedScenario, ::testing::ValuesIn(ShippedScenarios()),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

// The shipped gravity pair: without compensation the servos sag (a tip error far above the
// settling tolerance that never settles), with it they track as without gravity.
TEST(ShippedGravity, CompensationTracksFarBetter) {
  TempDir tmp;
  Solved off = LoadAndSolve(ShippedPath("gravity_uncompensated"));
  Solved on = LoadAndSolve(ShippedPath("gravity_compensated"));
  ASSERT_TRUE(off.s.sim.gravity && !off.s.sim.gravity_compensation);
  ASSERT_TRUE(on.s.sim.gravity && on.s.sim.gravity_compensation);
  const RunOutcome a = RunIt(off, tmp / "off", false), b = RunIt(on, tmp / "on", false);
  ASSERT_FALSE(a.diverged);
  ASSERT_FALSE(b.diverged);
  EXPECT_GT(Final(a, "tip_error"), 2e-3);  // a sag of more than 0.1 % of a link
  EXPECT_TRUE(a.summary["settling_time"].is_null());
  EXPECT_GT(Final(a, "max_joint_error"), 1e-5);
  EXPECT_LE(Final(b, "tip_error"), 1e-3);
  EXPECT_GT(Final(a, "tip_error"), 100 * Final(b, "tip_error"));
  EXPECT_GT(Final(a, "shape_rms"), Final(b, "shape_rms"));
  EXPECT_TRUE(b.summary["settling_time"].is_number());
}

// The shipped end-effector move (paper 2.4): each target is reached by the last module alone;
// the rest of the body keeps its joint targets (kinematically it does not move at all) and in
// simulation moves only by the servos' small dynamic give.
TEST(ShippedTipMove, OnlyTheLastModuleMoves) {
  TempDir tmp;
  Solved p = LoadAndSolve(ShippedPath("tip_move"));
  const RunOutcome r = RunIt(p, tmp / "out", false);
  ASSERT_FALSE(r.diverged);
  ASSERT_EQ(r.log.tip_moves.size(), p.s.sim.tip_targets.size());
  ASSERT_GE(r.log.tip_moves.size(), 2u);
  const double link = p.chain.length() / p.chain.joints();
  Eigen::Vector3d from = p.curve.point(p.curve.size() - 1);
  for (size_t k = 0; k < r.log.tip_moves.size(); ++k) {
    const TipMoveRecord& m = r.log.tip_moves[k];
    SCOPED_TRACE("tip move " + std::to_string(k));
    EXPECT_NEAR(m.time, p.s.sim.tip_targets[k].time, 1e-9);
    EXPECT_EQ(m.status, "converged");
    EXPECT_LT(m.kinematic_tip_error, 1e-6);
    EXPECT_LT(m.kinematic_body_motion, 1e-9);      // held joints: the body's FK is unchanged
    EXPECT_LT(m.body_motion, 0.1 * link);           // dynamic give of the held servos only
    EXPECT_GT((m.target - from).norm(), 20 * m.body_motion);  // the tip travels much farther
    EXPECT_LE(m.tip_goal_error, 2e-3);              // reached by the end of its window
    EXPECT_NEAR(m.tip_goal_error, m.tip_error, m.kinematic_tip_error + 1e-9);
    from = m.target;
  }
  EXPECT_LE(Final(r, "tip_goal_error"), 1e-3);
  EXPECT_LE(Final(r, "tip_error"), 1e-3);
  // the body's junctions end where the shape solve put them
  const int modules = p.chain.joints() / p.s.scheme.module_joints;
  for (int j = 1; j < modules; ++j) EXPECT_LE(Final(r, "junction" + std::to_string(j) + "_error"), 1e-3) << j;
  const Json& moves = r.summary["tip_moves"];
  ASSERT_EQ(moves.size(), r.log.tip_moves.size());
  for (const char* key : {"tip_error", "tip_goal_error", "body_motion", "kinematic_body_motion", "end"})
    EXPECT_TRUE(moves[0][key].is_number()) << key;
}

}  // namespace
}  // namespace hyperfit

namespace hyperfit {
namespace {

class MovingScenario : public ::testing::TestWithParam<std::string> {};

// Each shipped moving scenario, cut short: one log row per control tick with the documented
// columns, every tick's kinematic solution meets its junctions and follows the curve, the
// servos follow the targets, the summary gives each column's median and worst; its committed
// renders exist.
TEST_P(MovingScenario, TicksAtItsRateAndLogsEveryTick) {
  const std::string name = GetParam();
  TempDir tmp;
  Scenario s = LoadScenario(ShippedPath(name));
  s.sim.duration = 0.3;
  MjModelPtr model = LoadModel(s.model);
  const Chain chain = Chain::FromModel(model.get(), s.model);
  const Backbone curve = BuildCurve(s);
  const Pose base = BuildBase(s, curve, chain.model_base());
  const Motion motion = BuildMotion(s, curve, base, chain.length());
  ASSERT_TRUE(motion.moving());
  Scheme scheme(chain, s.scheme);
  const Motion::Sample s0 = motion.At(0);
  const SchemeResult first = scheme.Solve(s0.curve, s0.base);
  ASSERT_TRUE(first.all_met);
  RunOptions o;
  o.out_dir = tmp / "out";
  o.render = false;
  const RunOutcome r = RunMovingScenario(s, model.get(), chain, motion, first, &scheme, o);
  ASSERT_FALSE(r.diverged) << r.log.divergence;
  const CsvTable t = ReadCsvTable(tmp / "out/log.csv");
  ASSERT_EQ(t.columns, r.log.columns);
  for (const char* c : {"time", "solve_seconds", "overrun", "shape_rms", "shape_max", "tip_error", "junction1_error"})
    EXPECT_NE(std::find(t.columns.begin(), t.columns.end(), c), t.columns.end()) << c;
  for (const std::string what : {"target_", "qpos_", "force_"})
    for (int i = 0; i < chain.joints(); ++i)
      EXPECT_NE(std::find(t.columns.begin(), t.columns.end(), what + chain.joint_name(i)), t.columns.end());
  const int ticks = static_cast<int>(std::lround(s.sim.duration * s.control.rate_hz)) + 1;
  ASSERT_EQ(static_cast<int>(t.rows.size()), ticks);
  auto col = [&](const std::string& c) {
    return static_cast<int>(std::find(t.columns.begin(), t.columns.end(), c) - t.columns.begin());
  };
  for (int k = 0; k < ticks; ++k) {
    const std::vector<double>& row = t.rows[k];
    EXPECT_NEAR(row[0], k / s.control.rate_hz, 1e-9);
    for (double v : row) EXPECT_TRUE(std::isfinite(v));
    EXPECT_EQ(row[col("all_met")], 1) << "tick " << k;
    EXPECT_LT(row[col("kin_shape_max")], 1.0) << "tick " << k;
    // the servos follow: the tip within 1.4 % of the robot's length (0.5 on the 36-unit robots;
    // the lag shows at the far end of a long one)
    EXPECT_LT(row[col("tip_error")], 0.014 * chain.length()) << "tick " << k;
  }
  const Json& sm = r.summary;
  EXPECT_EQ(sm["control"]["ticks"].get<int>(), ticks);
  for (const char* c : {"shape_rms", "kin_shape_rms", "tip_error"}) {
    ASSERT_TRUE(sm["ticks"][c]["median"].is_number()) << c;
    EXPECT_LE(sm["ticks"][c]["median"].get<double>(), sm["ticks"][c]["worst"].get<double>()) << c;
  }
  EXPECT_TRUE(sm["tracking_lag"]["seconds"].is_number());
  // the wall-clock columns and the overruns are in timing.json, none in the summary
  EXPECT_EQ(WallTimeKeys(sm), std::vector<std::string>{});
  const Json timing = Json::parse(ReadText(tmp / "out/timing.json"));
  EXPECT_EQ(timing, r.timing);
  for (const char* c : {"solve_seconds", "overrun"}) {
    ASSERT_TRUE(timing["ticks"][c]["median"].is_number()) << c;
    EXPECT_LE(timing["ticks"][c]["median"].get<double>(), timing["ticks"][c]["worst"].get<double>()) << c;
  }
  EXPECT_TRUE(timing["control"]["overruns"].is_number_integer());
  EXPECT_TRUE(timing["first_solve"]["time"]["total"].is_number());
  EXPECT_TRUE(timing["timings"]["first_solve_seconds"].is_number());
  // run again from scratch (a fresh scheme): the same summary, byte for byte
  {
    Scheme scheme2(chain, s.scheme);
    const SchemeResult first2 = scheme2.Solve(s0.curve, s0.base);
    o.out_dir = tmp / "out2";
    RunMovingScenario(s, model.get(), chain, motion, first2, &scheme2, o);
    EXPECT_EQ(ReadText(tmp / "out2/summary.json"), ReadText(tmp / "out/summary.json"));
  }
  // the committed renders (scripts/run.sh regenerates them)
  const std::string committed = kSource + "/renders/" + name;
  ASSERT_TRUE(fs::exists(committed + "/summary.json")) << "run scripts/run.sh " << name;
  EXPECT_EQ(WallTimeKeys(Json::parse(ReadText(committed + "/summary.json"))), std::vector<std::string>{})
      << "the committed summary has wall times (scripts/run.sh " << name << ")";
#ifdef HYPERFIT_SIM_HAVE_RENDER
  for (const char* png : {"final.png", "errors.png", "still_1.png", "still_4.png"}) {
    ASSERT_TRUE(fs::exists(committed + "/" + png)) << png;
    EXPECT_GT(ReadPng(committed + "/" + png).Variance(), 20.0) << png;
  }
#endif
}

INSTANTIATE_TEST_SUITE_P(Scenarios, MovingScenario, ::testing::ValuesIn(ShippedScenarios(true)),
                         [](const ::testing::TestParamInfo<std::string>& i) { return i.param; });

}  // namespace
}  // namespace hyperfit
