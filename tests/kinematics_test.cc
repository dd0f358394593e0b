// Chain kinematics against MuJoCo and against finite differences.
#include <fstream>
#include <random>
#include <sstream>

#include <gtest/gtest.h>

#include "test_util.h"

namespace hyperfit {
namespace {

const std::vector<std::string> kPatterns = {"yaw-pitch", "pitch-yaw", "planar", "universal", "yaw-pitch-roll"};

TEST(Kinematics, Snake24LoadsAsSpecified) {
  MjModelPtr m = LoadModel(test::Source("models/snake24.xml"));
  EXPECT_EQ(m->njnt, 24);
  EXPECT_EQ(m->nu, 48);  // a position servo and a rate feed-forward motor per joint
  const Chain c = Chain::FromModel(m.get(), "snake24.xml");
  ASSERT_EQ(c.joints(), 24);
  for (int i = 0; i < 24; ++i) {
    EXPECT_EQ(m->jnt_type[i], mjJNT_HINGE);
    EXPECT_NEAR(c.lower(i), -70 * M_PI / 180, 1e-12);
    EXPECT_NEAR(c.upper(i), 70 * M_PI / 180, 1e-12);
    EXPECT_NEAR(c.link_length(i), 1.5, 1e-12);
    const Eigen::Vector3d expected = i % 2 == 0 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitY();
    EXPECT_NEAR((c.axis(i) - expected).norm(), 0, 1e-12) << "joint " << i;
  }
  ChainData d(c);
  std::vector<double> q(24, 0.0);
  ForwardKinematics(c, c.model_base(), q.data(), &d);
  EXPECT_NEAR((d.frames[24].p - Eigen::Vector3d(36, 0, 0)).norm(), 0, 1e-12);
}

// body i frame from the chain frames: E_{i-1} * Rot(u_i, q_i) * Trans(-a_i)
Pose BodyFrame(const Chain& c, const ChainData& d, const std::vector<double>& q, int i) {
  Pose X = d.frames[i];
  X.R = X.R * AxisRotation(c.axis(i), q[i]);
  X.p = X.p - X.R * c.anchor(i);
  return X;
}

TEST(Kinematics, MatchesMujocoForEveryPattern) {
  std::mt19937 rng(7);
  for (const std::string& pattern : kPatterns) {
    MjModelPtr m = test::Snake(pattern);
    MjDataPtr dm(mj_makeData(m.get()));
    const Chain c = Chain::FromModel(m.get(), pattern);
    ChainData d(c);
    const int n = c.joints();
    std::vector<mjtNum> jacp(3 * m->nv), jacr(3 * m->nv);
    Eigen::MatrixXd J(6, n), Jp(3, n);
    for (int trial = 0; trial < 20; ++trial) {
      const std::vector<double> q = test::RandomQ(c, rng);
      for (int i = 0; i < n; ++i) dm->qpos[c.qpos_adr(i)] = q[i];
      mj_kinematics(m.get(), dm.get());
      mj_comPos(m.get(), dm.get());
      ForwardKinematics(c, c.model_base(), q.data(), &d);
      for (int i = 0; i < n; ++i) {
        const Pose X = BodyFrame(c, d, q, i);
        const int b = c.body(i);
        EXPECT_NEAR((X.p - Eigen::Map<const Eigen::Vector3d>(dm->xpos + 3 * b)).norm(), 0, 1e-10) << pattern;
        Eigen::Matrix3d R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(dm->xmat + 9 * b);
        EXPECT_NEAR((X.R - R).norm(), 0, 1e-10) << pattern;
      }
      // tip frame and its Jacobian
      const int s = c.tip_site();
      EXPECT_NEAR((d.frames[n].p - Eigen::Map<const Eigen::Vector3d>(dm->site_xpos + 3 * s)).norm(), 0, 1e-10);
      mj_jacSite(m.get(), dm.get(), jacp.data(), jacr.data(), s);
      FrameJacobian(c, d, n - 1, J);
      for (int i = 0; i < n; ++i)
        for (int r = 0; r < 3; ++r) {
          EXPECT_NEAR(J(r, i), jacp[r * m->nv + c.dof_adr(i)], 1e-10) << pattern;
          EXPECT_NEAR(J(3 + r, i), jacr[r * m->nv + c.dof_adr(i)], 1e-10) << pattern;
        }
      // point Jacobian of an interior link end, as mj_jac on the link's body
      const int link = n / 2;
      PointJacobian(c, d, link, Jp);
      mj_jac(m.get(), dm.get(), jacp.data(), nullptr, d.frames[link + 1].p.data(), c.body(link));
      for (int i = 0; i < n; ++i)
        for (int r = 0; r < 3; ++r) EXPECT_NEAR(Jp(r, i), jacp[r * m->nv + c.dof_adr(i)], 1e-10);
    }
  }
}

TEST(Kinematics, SubChainIsTheModuleInItsBaseFrame) {
  std::mt19937 rng(11);
  for (const std::string& pattern : kPatterns) {
    MjModelPtr m = test::Snake(pattern);
    const Chain c = Chain::FromModel(m.get(), pattern);
    const Chain sub = c.Sub(8, 8);
    ChainData d(c), ds(sub);
    const std::vector<double> q = test::RandomQ(c, rng);
    ForwardKinematics(c, c.model_base(), q.data(), &d);
    ForwardKinematics(sub, Pose(), q.data() + 8, &ds);
    const Pose base_inv = d.frames[8].Inverse();
    for (int i = 0; i <= 8; ++i) {
      const Pose expected = base_inv * d.frames[8 + i];
      EXPECT_NEAR((ds.frames[i].p - expected.p).norm(), 0, 1e-12);
      EXPECT_NEAR((ds.frames[i].R - expected.R).norm(), 0, 1e-12);
    }
  }
}

TEST(Kinematics, ConcatJoinsChainsEndToEnd) {
  // two generated 24-joint yaw-pitch snakes joined are the generated 48-joint snake
  MjModelPtr a = test::Snake("yaw-pitch", 24), b = test::Snake("yaw-pitch", 48);
  const Chain ca = Chain::FromModel(a.get(), "a"), cb = Chain::FromModel(b.get(), "b");
  const Chain c = Chain::Concat(ca, ca.Sub(0, 24));
  ASSERT_EQ(c.joints(), 48);
  std::mt19937 rng(5);
  const std::vector<double> q = test::RandomQ(cb, rng);
  ChainData dc(c), db(cb);
  ForwardKinematics(c, cb.model_base(), q.data(), &dc);
  ForwardKinematics(cb, cb.model_base(), q.data(), &db);
  for (int i = 0; i <= 48; ++i) {
    EXPECT_NEAR((dc.frames[i].p - db.frames[i].p).norm(), 0, 1e-12);
    EXPECT_NEAR((dc.frames[i].R - db.frames[i].R).norm(), 0, 1e-12);
  }
  EXPECT_EQ(c.qpos_adr(30), -1);  // no MuJoCo ids
}

TEST(Kinematics, JacobianMatchesCentralDifferences) {
  std::mt19937 rng(3);
  for (const std::string& pattern : kPatterns) {
    MjModelPtr m = test::Snake(pattern);
    const Chain full = Chain::FromModel(m.get(), pattern);
    for (const Chain& c : {full, full.Sub(0, 8), full.Sub(16, 8)}) {
      const int n = c.joints();
      ChainData d(c), dp(c), dn(c);
      std::vector<double> q = test::RandomQ(c, rng);
      ForwardKinematics(c, Pose(), q.data(), &d);
      Eigen::MatrixXd J(6, n);
      const int frame = n - 1;
      FrameJacobian(c, d, frame, J);
      const double h = 1e-6;
      for (int j = 0; j < n; ++j) {
        std::vector<double> qp = q, qn = q;
        qp[j] += h;
        qn[j] -= h;
        ForwardKinematics(c, Pose(), qp.data(), &dp);
        ForwardKinematics(c, Pose(), qn.data(), &dn);
        const Eigen::Vector3d v = (dp.frames[frame + 1].p - dn.frames[frame + 1].p) / (2 * h);
        const Eigen::AngleAxisd aa(dp.frames[frame + 1].R * dn.frames[frame + 1].R.transpose());
        const Eigen::Vector3d w = aa.axis() * aa.angle() / (2 * h);
        EXPECT_NEAR((J.col(j).head<3>() - v).norm(), 0, 1e-6) << pattern << " joint " << j;
        EXPECT_NEAR((J.col(j).tail<3>() - w).norm(), 0, 1e-6) << pattern << " joint " << j;
      }
    }
  }
}

void ExpectRejected(const std::string& xml, const std::string& fragment) {
  MjModelPtr m = LoadModelFromString(xml);
  try {
    Chain::FromModel(m.get(), "bad.xml");
    FAIL() << "accepted a model that should be rejected (" << fragment << ")";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.xml"), std::string::npos) << msg;
    EXPECT_NE(msg.find(fragment), std::string::npos) << msg;
  }
}

TEST(Kinematics, RejectsWhatIsNotASerialHingeChain) {
  const std::string head = "<mujoco><worldbody>";
  const std::string tail = "</worldbody></mujoco>";
  ExpectRejected(head +
                     "<body name='a'><joint name='ja' type='ball'/><geom size='0.1'/>"
                     "<site name='tip'/></body>" + tail,
                 "ja");
  ExpectRejected(head +
                     "<body name='a'><freejoint name='fj'/><geom size='0.1'/><site name='tip'/></body>" + tail,
                 "fj");
  ExpectRejected(head +
                     "<body name='a'><joint name='j1' limited='true' range='-1 1'/><geom size='0.1'/>"
                     "<body name='b' pos='1 0 0'><joint name='j2' limited='true' range='-1 1'/><geom size='0.1'/></body>"
                     "<body name='c' pos='1 0 0'><joint name='j3' limited='true' range='-1 1'/><geom size='0.1'/>"
                     "<site name='tip'/></body></body>" + tail,
                 "branches");
  ExpectRejected(head + "<body name='a'><joint name='j1' limited='true' range='-1 1'/><geom size='0.1'/></body>" + tail,
                 "tip");
  ExpectRejected(head +
                     "<body name='a'><joint name='j1' limited='false'/><geom size='0.1'/><site name='tip'/></body>" + tail,
                 "j1");
  ExpectRejected("<mujoco><worldbody><geom type='plane' size='1 1 1'/></worldbody></mujoco>", "no joints");
}

std::string ReadFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// models/snake24_insertion.xml: snake24 on a carriage (slide joint and actuator 'insertion').
// The chain is the 24 hinges, as in snake24; the slide is described apart, and the base moves
// with it along the slide axis.
TEST(Kinematics, InsertionModelLoadsWith24HingesAndAnInsertionJoint) {
  MjModelPtr m = LoadModel(test::Source("models/scene_insertion.xml"));
  MjModelPtr plain = LoadModel(test::Source("models/snake24.xml"));
  EXPECT_EQ(m->njnt, 25);
  EXPECT_EQ(m->nu, 50);  // a servo and a rate motor per joint, the slide's included
  const Chain c = Chain::FromModel(m.get(), "scene_insertion.xml");
  const Chain p = Chain::FromModel(plain.get(), "snake24.xml");
  ASSERT_EQ(c.joints(), 24);
  const int js = mj_name2id(m.get(), mjOBJ_JOINT, "insertion");
  ASSERT_GE(js, 0);
  EXPECT_EQ(c.insertion_joint(), js);
  EXPECT_EQ(m->jnt_type[js], mjJNT_SLIDE);
  EXPECT_EQ(c.insertion_qpos_adr(), m->jnt_qposadr[js]);
  EXPECT_EQ(c.insertion_dof_adr(), m->jnt_dofadr[js]);
  EXPECT_EQ(c.insertion_body(), mj_name2id(m.get(), mjOBJ_BODY, "carriage"));
  EXPECT_NEAR((c.insertion_axis() - Eigen::Vector3d::UnitX()).norm(), 0, 1e-12);
  EXPECT_EQ(c.insertion_lower(), 0.0);
  EXPECT_EQ(c.insertion_upper(), 12.0);
  const int a = mj_name2id(m.get(), mjOBJ_ACTUATOR, "insertion");
  ASSERT_GE(a, 0);
  EXPECT_EQ(m->actuator_trnid[2 * a], js);
  // the hinges: the same chain as snake24's, root body link1, every hinge actuated
  EXPECT_EQ(c.root_body(), mj_name2id(m.get(), mjOBJ_BODY, "link1"));
  for (int i = 0; i < 24; ++i) {
    EXPECT_EQ(c.joint_name(i), "j" + std::to_string(i + 1));
    EXPECT_EQ(m->jnt_type[m->dof_jntid[c.dof_adr(i)]], mjJNT_HINGE);
    EXPECT_NEAR((c.axis(i) - p.axis(i)).norm(), 0, 1e-12);
    EXPECT_NEAR((c.link(i).p - p.link(i).p).norm(), 0, 1e-12);
    EXPECT_EQ(c.lower(i), p.lower(i));
    EXPECT_EQ(c.upper(i), p.upper(i));
  }
  EXPECT_NEAR((c.model_base().p - p.model_base().p).norm(), 0, 1e-12);
  EXPECT_NEAR((c.model_base().R - p.model_base().R).norm(), 0, 1e-12);
  // without a carriage nothing changes
  EXPECT_EQ(p.insertion_joint(), -1);
  EXPECT_EQ(p.insertion_qpos_adr(), -1);
  EXPECT_NEAR((p.BaseAtInsertion(p.model_base(), 3.0).p - p.model_base().p).norm(), 0, 0);
  // the committed files are the generator's output (hyperfit gen --name snake24_insertion --insertion 12)
  SnakeSpec spec;
  spec.name = "snake24_insertion";
  spec.insertion = 12;
  EXPECT_EQ(SnakeXml(spec), ReadFile(test::Source("models/snake24_insertion.xml")));
  EXPECT_EQ(SceneXml(spec, "snake24_insertion.xml"), ReadFile(test::Source("models/scene_insertion.xml")));
  // sub-chains and joined chains carry no MuJoCo ids, hence no insertion
  EXPECT_EQ(c.Sub(0, 8).insertion_joint(), -1);
  EXPECT_EQ(Chain::Concat(c, c.Sub(0, 8)).insertion_joint(), -1);

  // MuJoCo at insertion s and joint angles q: every joint anchor and the tip where the chain's
  // forward kinematics puts them from BaseAtInsertion(model_base, s)
  std::mt19937 rng(7);
  MjDataPtr d(mj_makeData(m.get()));
  for (double s : {0.0, 4.5, 12.0}) {
    const std::vector<double> q = test::RandomQ(c, rng);
    d->qpos[c.insertion_qpos_adr()] = s;
    for (int i = 0; i < 24; ++i) d->qpos[c.qpos_adr(i)] = q[i];
    mj_kinematics(m.get(), d.get());
    ChainData cd(c);
    ForwardKinematics(c, c.BaseAtInsertion(c.model_base(), s), q.data(), &cd);
    for (int i = 0; i < 24; ++i) {
      const Eigen::Vector3d anchor(d->xanchor + 3 * m->dof_jntid[c.dof_adr(i)]);
      EXPECT_NEAR((cd.frames[i].p - anchor).norm(), 0, 1e-9) << "s " << s << " joint " << i;
    }
    const Eigen::Vector3d tip(d->site_xpos + 3 * c.tip_site());
    EXPECT_NEAR((cd.frames[24].p - tip).norm(), 0, 1e-9) << "s " << s;
  }
}

TEST(Kinematics, RejectsTwoSlidesOrASlideInsideTheChain) {
  const std::string head = "<mujoco><worldbody>";
  const std::string tail = "</worldbody></mujoco>";
  const std::string hinge_with_tip =
      "<body name='a'><joint name='j1' limited='true' range='-1 1'/><geom size='0.1'/><site name='tip'/></body>";
  auto slide = [](const std::string& name) {
    return "<joint name='" + name + "' type='slide' axis='1 0 0' limited='true' range='0 1'/><geom size='0.1'/>";
  };
  // one carriage is fine, two stacked carriages are not
  EXPECT_EQ(Chain::FromModel(LoadModelFromString(head + "<body name='c'>" + slide("s1") + hinge_with_tip + "</body>" + tail).get(),
                             "ok.xml")
                .joints(),
            1);
  ExpectRejected(head + "<body name='c1'>" + slide("s1") + "<body name='c2'>" + slide("s2") + hinge_with_tip +
                     "</body></body>" + tail,
                 "'s1' and 's2' are both slide joints");
  // two slides on the carriage body
  ExpectRejected(head + "<body name='c'>" + slide("s1") +
                     "<joint name='s2' type='slide' axis='0 1 0' limited='true' range='0 1'/>" + hinge_with_tip +
                     "</body>" + tail,
                 "body 'c' has 2 joints");
  // a slide inside the chain: the current error, naming the joint
  ExpectRejected(head +
                     "<body name='a'><joint name='j1' limited='true' range='-1 1'/><geom size='0.1'/>"
                     "<body name='b' pos='1 0 0'>" + slide("sb") +
                     "<body name='c' pos='1 0 0'><joint name='j3' limited='true' range='-1 1'/><geom size='0.1'/>"
                     "<site name='tip'/></body></body></body>" + tail,
                 "joint 'sb' is a slide joint; only hinge joints are supported");
  // a slide after the chain, on a body of its own
  ExpectRejected(head + hinge_with_tip + "<body name='z' pos='0 3 0'>" + slide("sz") + "</body>" + tail,
                 "joint 'sz' is a slide joint; only hinge joints are supported");
  // a slide that does not carry the chain
  ExpectRejected(head + "<body name='z' pos='0 3 0'>" + slide("sz") + "</body>" + hinge_with_tip + tail,
                 "slide joint 'sz' is not on an ancestor of the first hinge");
  // an unlimited carriage
  ExpectRejected(head + "<body name='c'><joint name='s1' type='slide' axis='1 0 0'/><geom size='0.1'/>" + hinge_with_tip +
                     "</body>" + tail,
                 "joint 's1' has no limits");
  // other joint types on the carriage's place: the current errors
  ExpectRejected(head + "<body name='c'><joint name='bj' type='ball'/><geom size='0.1'/>" + hinge_with_tip + "</body>" +
                     tail,
                 "joint 'bj' is a ball joint; only hinge joints are supported");
}

TEST(Kinematics, MissingAndMalformedFilesNameTheFile) {
  try {
    LoadModel("/nonexistent/robot.xml");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/robot.xml"), std::string::npos);
  }
  EXPECT_THROW(LoadModelFromString("<mujoco><worldbody><body><geom type='nonsense'/></body></worldbody></mujoco>"),
               std::runtime_error);
}

}  // namespace
}  // namespace hyperfit
