// Scenario files: the shipped ones load; bad values are named with file, line and key.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "hyperfit/io/scenario.h"
#include "test_util.h"

namespace hyperfit {
namespace {

TEST(Scenario, PaperScenariosHoldThePaperSetUp) {
  for (const char* name : {"paper_2d", "paper_3d"}) {
    const Scenario s = LoadScenario(test::Source(std::string("scenarios/") + name + ".yaml"));
    EXPECT_EQ(s.name, name);
    EXPECT_EQ(s.curve.type, "bezier");
    EXPECT_EQ(s.curve.points.size(), 7u);
    EXPECT_EQ(s.scheme.module_joints, 8);
    EXPECT_EQ(s.scheme.fit.k, 2);
    EXPECT_DOUBLE_EQ(s.scheme.epsilon, 0.05);
    EXPECT_NEAR(s.scheme.fit.step, 5 * kDeg, 1e-15);
    EXPECT_NEAR(s.scheme.fit.q_max, 70 * kDeg, 1e-15);
    const Backbone b = BuildCurve(s);
    EXPECT_GT(b.length(), 36);
  }
}

std::string Write(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

TEST(Scenario, ErrorsNameFileLineAndKey) {
  const std::string model = test::Source("models/scene.xml");
  const std::string path = Write("typo.yaml", "model: " + model +
                                                  "\ncurve:\n  type: bezier\n  control_points: [[0,0,0],[1,0,0]]\n"
                                                  "scheme:\n  kk: 2\n");
  try {
    LoadScenario(path);
    FAIL();
  } catch (const ScenarioError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("typo.yaml:6"), std::string::npos) << msg;
    EXPECT_NE(msg.find("scheme.kk"), std::string::npos) << msg;
    EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
  }
}

// every setting a scenario can hold that no shipped scenario sets, read into its field
TEST(Scenario, ReadsEveryRarelyUsedSetting) {
  const std::string model = test::Source("models/scene.xml");
  const std::string path = Write("every_key.yaml", "name: every_key\ndescription: all the settings\nmodel: " + model +
                                                       "\n"
                                                       "curve:\n  type: polyline\n  points: [[0,0,0],[20,0,0],[40,1,0]]\n"
                                                       "  spacing: 0.01\n"
                                                       "control: {rate_hz: 50}\n"
                                                       "base: {align: x, pos: [1, 2, 3], roll_deg: 30}\n"
                                                       "scheme:\n  method: paper\n  module_joints: 8\n  epsilon: 0.04\n"
                                                       "  k: 3\n  commit: 1\n  threads: 2\n"
                                                       "  grid: {min_deg: -60, max_deg: 50, step_deg: 2.5}\n"
                                                       "  candidates: {shifts: 2, rolls: 4}\n"
                                                       "  refine: {iterations: 7, starts: 0}\n"
                                                       "  wln: {iterations: 50, tol: 1e-8}\n"
                                                       "sim:\n  duration: 3\n  move_time: 1\n  gravity: true\n"
                                                       "  gravity_compensation: yes\n  log_every: 5\n  settle_tol: 0.01\n"
                                                       "  faults: [{time: 0.5, kind: nan_ctrl, module: 2}, {time: 1.5}]\n"
                                                       "render:\n  width: 320\n  height: 240\n  fps: 5\n  camera: top\n"
                                                       "  lookat: [1, 2, 3]\n  distance: 30\n  azimuth: 45\n  elevation: -30\n"
                                                       "  video: false\n");
  const Scenario s = LoadScenario(path);
  EXPECT_EQ(s.name, "every_key");
  EXPECT_EQ(s.description, "all the settings");
  EXPECT_EQ(s.curve.type, "polyline");
  EXPECT_EQ(s.curve.points.size(), 3u);
  EXPECT_DOUBLE_EQ(s.control.rate_hz, 50);
  EXPECT_EQ(s.base.align, "x");
  EXPECT_TRUE(s.base.has_pos);
  EXPECT_EQ(s.base.pos, Eigen::Vector3d(1, 2, 3));
  EXPECT_FALSE(s.base.roll_auto);
  EXPECT_NEAR(s.base.roll, 30 * kDeg, 1e-15);
  EXPECT_FALSE(s.scheme.base_roll);  // not align: tangent
  const SchemeParams& p = s.scheme;
  EXPECT_EQ(p.method, Method::kPaper);
  EXPECT_DOUBLE_EQ(p.epsilon, 0.04);
  EXPECT_EQ(p.fit.k, 3);
  EXPECT_EQ(p.fit.commit, 1);
  EXPECT_EQ(p.threads, 2);
  EXPECT_NEAR(p.fit.q_min, -60 * kDeg, 1e-15);
  EXPECT_NEAR(p.fit.q_max, 50 * kDeg, 1e-15);
  EXPECT_NEAR(p.fit.step, 2.5 * kDeg, 1e-15);
  EXPECT_EQ(p.candidates.shifts, 2);
  EXPECT_EQ(p.candidates.rolls, 4);
  EXPECT_EQ(p.refine.iterations, 7);
  EXPECT_EQ(p.refine.starts, 0);
  EXPECT_EQ(p.wln.max_iterations, 50);
  EXPECT_DOUBLE_EQ(p.wln.tol_pos, 1e-8);
  EXPECT_DOUBLE_EQ(p.wln.tol_rot, 1e-8);
  EXPECT_DOUBLE_EQ(s.sim.duration, 3);
  EXPECT_DOUBLE_EQ(s.sim.move_time, 1);
  EXPECT_TRUE(s.sim.gravity);
  EXPECT_TRUE(s.sim.gravity_compensation);
  EXPECT_EQ(s.sim.log_every, 5);
  EXPECT_DOUBLE_EQ(s.sim.settle_tol, 0.01);
  ASSERT_EQ(s.sim.faults.size(), 2u);
  EXPECT_EQ(s.sim.faults[0].kind, "nan_ctrl");
  EXPECT_EQ(s.sim.faults[0].module, 2);
  EXPECT_EQ(s.sim.faults[1].kind, "controller");  // the defaults
  EXPECT_EQ(s.sim.faults[1].module, 1);
  EXPECT_EQ(s.render.width, 320);
  EXPECT_EQ(s.render.height, 240);
  EXPECT_DOUBLE_EQ(s.render.fps, 5);
  EXPECT_EQ(s.render.camera, "top");
  EXPECT_EQ(s.render.lookat, Eigen::Vector3d(1, 2, 3));
  EXPECT_DOUBLE_EQ(s.render.distance, 30);
  EXPECT_DOUBLE_EQ(s.render.azimuth, 45);
  EXPECT_DOUBLE_EQ(s.render.elevation, -30);
  EXPECT_FALSE(s.render.video);
}

// a polyline from a CSV file (resolved next to the scenario) and a helix with every setting
TEST(Scenario, ReadsPolylineFilesAndHelices) {
  const std::string model = test::Source("models/scene.xml");
  const std::string csv = Write("every_key_points.csv", "# x, y, z\n0,0,0\n20,0,0\n40,1,0\n");
  const Scenario file = LoadScenario(Write("csv_curve.yaml", "model: " + model +
                                                                 "\ncurve: {type: polyline, file: every_key_points.csv}\n"));
  EXPECT_TRUE(std::filesystem::equivalent(file.curve.file, csv)) << file.curve.file;
  EXPECT_NEAR(BuildCurve(file).length(), 20 + std::hypot(20.0, 1.0), 1e-3);  // (the corner resampled)
  const Scenario helix = LoadScenario(Write("helix.yaml", "model: " + model +
                                                              "\ncurve: {type: helix, radius: 4, pitch: 2, turns: 1.5, "
                                                              "center: [1, 0, 0]}\n"));
  EXPECT_DOUBLE_EQ(helix.curve.radius, 4);
  EXPECT_DOUBLE_EQ(helix.curve.pitch, 2);
  EXPECT_DOUBLE_EQ(helix.curve.turns, 1.5);
  EXPECT_EQ(helix.curve.center, Eigen::Vector3d(1, 0, 0));
}

// the scheme's ranges are SchemeParams::Check's, reported at the scenario key with its line
TEST(Scenario, SchemeRangesAreTheSettingsOwn) {
  const std::string model = test::Source("models/scene.xml");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"commit: 3", "bad_range.yaml:6: scheme.commit: value 3 out of range [0, k = 2] (0: k)"},
      {"threads: 999", "bad_range.yaml:6: scheme.threads: value 999 out of range [0, 256]"},
      {"grid: {min_deg: -200}", "bad_range.yaml:6: scheme.grid.min_deg: value -200 out of range [-180, 180]"},
      {"grid: {max_deg: 190}", "bad_range.yaml:6: scheme.grid.max_deg: value 190 out of range [-180, 180]"},
      {"candidates: {shifts: 21}", "bad_range.yaml:6: scheme.candidates.shifts: value 21 out of range [0, 20]"},
      {"refine: {iterations: -1}", "bad_range.yaml:6: scheme.refine.iterations: value -1 out of range [0, 10000]"},
      {"wln: {iterations: 0}", "bad_range.yaml:6: scheme.wln.iterations: value 0 out of range [1, 100000]"},
      {"k: 1e12", "bad_range.yaml:6: scheme.k: value 1e12 is too large for an integer"},
  };
  for (const auto& [setting, message] : cases) {
    const std::string path = Write("bad_range.yaml", "model: " + model +
                                                         "\ncurve:\n  type: bezier\n  control_points: [[0,0,0],[1,0,0]]\n"
                                                         "scheme:\n  " + setting + "\n");
    try {
      LoadScenario(path);
      ADD_FAILURE() << setting;
    } catch (const ScenarioError& e) {
      EXPECT_EQ(e.what(), path.substr(0, path.size() - std::string("bad_range.yaml").size()) + message) << setting;
    }
  }
}

}  // namespace
}  // namespace hyperfit
