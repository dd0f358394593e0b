// Scenario files: the shipped ones load; bad values are named with file, line and key.
#include <fstream>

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

}  // namespace
}  // namespace hyperfit
