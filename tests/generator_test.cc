// The committed models are the generator's output, byte for byte.
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "hyperfit/model/mujoco_util.h"
#include "test_util.h"

namespace hyperfit {
namespace {

std::string Read(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(Generator, ReproducesCommittedSnake24) {
  const SnakeSpec spec;  // the defaults are the paper's robot
  EXPECT_EQ(SnakeXml(spec), Read(test::Source("models/snake24.xml")));
  EXPECT_EQ(SceneXml(spec, "snake24.xml"), Read(test::Source("models/scene.xml")));
}

// the longer robot and the planar robot of the shipped scenarios (see their comments)
TEST(Generator, ReproducesCommittedSnake48AndPlanar24) {
  SnakeSpec snake48;
  snake48.name = "snake48";
  snake48.joints = 48;
  EXPECT_EQ(SnakeXml(snake48), Read(test::Source("models/snake48.xml")));
  EXPECT_EQ(SceneXml(snake48, "snake48.xml"), Read(test::Source("models/scene48.xml")));
  SnakeSpec planar;
  planar.name = "planar24";
  planar.pattern = "planar";
  EXPECT_EQ(SnakeXml(planar), Read(test::Source("models/planar24.xml")));
  EXPECT_EQ(SceneXml(planar, "planar24.xml"), Read(test::Source("models/scene_planar24.xml")));
}

TEST(Generator, EveryPatternCompilesWithAServoAndARateMotorPerJoint) {
  for (const std::string p : {"yaw-pitch", "pitch-yaw", "planar", "universal", "yaw-pitch-roll"}) {
    for (int joints : {8, 24, 48}) {
      MjModelPtr m = test::Snake(p, joints);
      EXPECT_EQ(m->njnt, joints) << p;
      EXPECT_EQ(m->nu, 2 * joints) << p;
      // the servos first, then the rate motors, each in joint order; the rate motors' range is
      // the declared speed limit
      for (int a = 0; a < m->nu; ++a) EXPECT_EQ(m->actuator_trnid[2 * a], a % joints);
      for (int a = joints; a < m->nu; ++a) EXPECT_DOUBLE_EQ(m->actuator_ctrlrange[2 * a + 1], 3.0);
      EXPECT_DOUBLE_EQ(DeclaredSpeedLimit(m.get(), Chain::FromModel(m.get(), p)), 3.0) << p;
      EXPECT_GE(mj_name2id(m.get(), mjOBJ_SITE, "tip"), 0);
    }
  }
  EXPECT_THROW(PatternFor("zigzag"), std::invalid_argument);
}

TEST(Generator, ServosHoldStillAndTrackAStep) {
  // the servo gains keep the straight snake still and settle a small step within a second
  MjModelPtr m = LoadModel(test::Source("models/snake24.xml"));
  MjDataPtr d(mj_makeData(m.get()));
  const int n = m->njnt;  // the servos are actuators 0..n-1; the rate motors stay at rate 0
  for (int i = 0; i < n; ++i) d->ctrl[i] = 0.1 * ((i % 3) - 1);
  for (int s = 0; s < 3000; ++s) mj_step(m.get(), d.get());
  for (int i = 0; i < n; ++i) EXPECT_NEAR(d->qpos[i], d->ctrl[i], 1e-4) << "joint " << i;
}

}  // namespace
}  // namespace hyperfit
