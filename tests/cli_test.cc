// The hyperfit binary: `gen` writes the committed models, `solve --keyframe` writes a keyframe
// MuJoCo loads back bit for bit, `--version`; and the keyframe writer on a model whose qpos
// layout is not the hinges' (an insertion slide first).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "hyperfit/io/keyframe.h"
#include "hyperfit/io/report.h"
#include "hyperfit/model/chain.h"
#include "hyperfit/model/mujoco_util.h"
#include "test_util.h"

#ifndef HYPERFIT_APP
#error "HYPERFIT_APP must name the hyperfit binary"
#endif

namespace hyperfit {
namespace {

namespace fs = std::filesystem;

std::string ReadText(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  ASSERT_TRUE(f.good()) << path;
}

using test::TempDir;

// Runs the hyperfit binary with `args` (shell words); its exit code, stdout and stderr.
struct Ran {
  int code = -1;
  std::string out, err;
};
Ran Hyperfit(const TempDir& tmp, const std::string& args) {
  const std::string out = tmp / "stdout.txt", err = tmp / "stderr.txt";
  const std::string cmd = std::string("'") + HYPERFIT_APP + "' " + args + " >'" + out + "' 2>'" + err + "'";
  const int status = std::system(cmd.c_str());
  Ran r;
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = ReadText(out);
  r.err = ReadText(err);
  fs::remove(out);
  fs::remove(err);
  return r;
}

int Lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n + (!s.empty() && s.back() != '\n');
}

bool SameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// ---- hyperfit gen ----

// Each committed model and scene is `hyperfit gen`'s output with the documented options.
TEST(CliGen, WritesTheCommittedModelsByteForByte) {
  struct Case {
    std::string options, robot, scene;
  };
  const std::vector<Case> cases{
      {"", "snake24.xml", "scene.xml"},
      {"--name snake48 --joints 48", "snake48.xml", "scene48.xml"},
      {"--name planar24 --pattern planar", "planar24.xml", "scene_planar24.xml"},
      {"--name snake24_insertion --insertion 12", "snake24_insertion.xml", "scene_insertion.xml"},
  };
  for (const Case& c : cases) {
    TempDir tmp;
    const Ran r = Hyperfit(tmp, "gen " + c.options + " --out '" + (tmp / c.robot) + "' --scene '" + (tmp / c.scene) + "'");
    ASSERT_EQ(r.code, 0) << c.options << ": " << r.err;
    EXPECT_EQ(r.out, "");
    EXPECT_EQ(ReadText(tmp / c.robot), ReadText(test::Source("models/" + c.robot))) << c.robot;
    EXPECT_EQ(ReadText(tmp / c.scene), ReadText(test::Source("models/" + c.scene))) << c.scene;
  }
  // without --out the robot goes to stdout
  TempDir tmp;
  const Ran r = Hyperfit(tmp, "gen");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, ReadText(test::Source("models/snake24.xml")));
}

// Bad options: one line on stderr naming the option, exit code 2, nothing written.
TEST(CliGen, RejectsBadOptionsAndWritesNothing) {
  TempDir tmp;
  const std::string out = tmp / "robot.xml";
  struct Case {
    std::string args, fragment;
  };
  const std::vector<Case> cases{
      {"--joints 0", "--joints"},
      {"--joints two", "--joints"},
      {"--module 0", "--module"},
      {"--pattern spiral", "--pattern"},
      {"--link 0", "--link"},
      {"--link nan", "--link"},
      {"--link inf", "--link"},
      {"--insertion -1", "--insertion"},
      {"--name 'a\"b'", "--name"},
      {"--bogus", "--bogus"},
      {"--scene '" + tmp.path() + "'", "--scene: " + tmp.path() + ": is a folder"},
      {"--scene /nonexistent/scene.xml", "--scene: /nonexistent/scene.xml: folder /nonexistent does not exist"},
  };
  for (const Case& c : cases) {
    const Ran r = Hyperfit(tmp, "gen --out '" + out + "' " + c.args);
    EXPECT_EQ(r.code, 2) << c.args;
    EXPECT_EQ(Lines(r.err), 1) << c.args << ": " << r.err;
    EXPECT_NE(r.err.find(c.fragment), std::string::npos) << c.args << ": " << r.err;
    EXPECT_EQ(r.out, "") << c.args;
    EXPECT_FALSE(fs::exists(out)) << c.args;
  }
  EXPECT_TRUE(fs::is_empty(tmp.path()));  // no temporary or probe file either
}

// ---- hyperfit --version ----

TEST(CliVersion, PrintsTheProjectVersion) {
  TempDir tmp;
  const Ran r = Hyperfit(tmp, "--version");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.out, std::string("hyperfit ") + HYPERFIT_VERSION + "\n");
}

// ---- hyperfit solve --keyframe ----

// The model `wrapper` names with the keyframe file included after it: MuJoCo resolves every
// <include> against the main file's folder, so the wrapper, the scene, the robot file and the
// keyframe all sit in `dir` (copies of the committed models).
MjModelPtr LoadWithKeyframe(const TempDir& dir, const std::string& scene, const std::string& robot,
                            const std::string& keyframe) {
  fs::copy_file(test::Source("models/" + scene), dir / scene, fs::copy_options::overwrite_existing);
  fs::copy_file(test::Source("models/" + robot), dir / robot, fs::copy_options::overwrite_existing);
  WriteText(dir / "wrapper.xml",
            "<mujoco>\n  <include file=\"" + scene + "\"/>\n  <include file=\"" + keyframe + "\"/>\n</mujoco>\n");
  return LoadModel(dir / "wrapper.xml");
}

// `hyperfit solve paper_2d --keyframe K`: with K included after models/scene.xml, MuJoCo has one
// more key, named paper_2d, whose qpos is the solve's q bit for bit.
TEST(CliKeyframe, SolveWritesAKeyframeMujocoLoadsBitForBit) {
  TempDir tmp;
  const std::string key = tmp / "paper_2d_key.xml";
  const Ran r = Hyperfit(tmp, "solve '" + test::Source("scenarios/paper_2d.yaml") + "' --keyframe '" + key + "'");
  ASSERT_EQ(r.code, 0) << r.err;
  const Json j = Json::parse(r.out);
  const std::vector<double> q = j["q"].get<std::vector<double>>();
  ASSERT_EQ(q.size(), 24u);
  for (const auto& e : fs::directory_iterator(tmp.path()))  // no temporary left beside it
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();

  const MjModelPtr plain = LoadModel(test::Source("models/scene.xml"));
  const MjModelPtr m = LoadWithKeyframe(tmp, "scene.xml", "snake24.xml", "paper_2d_key.xml");
  ASSERT_EQ(m->nkey, plain->nkey + 1);  // the model's own "home" and ours
  const int k = mj_name2id(m.get(), mjOBJ_KEY, "paper_2d");
  ASSERT_GE(k, 0);
  const Chain chain = Chain::FromModel(m.get(), "wrapper.xml");
  ASSERT_EQ(chain.joints(), 24);
  ASSERT_EQ(m->nq, 24);
  const double* key_qpos = m->key_qpos + k * m->nq;
  for (int i = 0; i < chain.joints(); ++i)
    EXPECT_TRUE(SameBits(key_qpos[chain.qpos_adr(i)], q[i]))
        << chain.joint_name(i) << ": " << key_qpos[chain.qpos_adr(i)] << " vs " << q[i];

  // paper_2d's base follows the curve's start tangent, not the model's root pose: the file says
  // that the key cannot carry it
  const std::vector<double> pos = j["base"]["pos"], quat = j["base"]["quat"];
  const Pose base = Pose::FromPosQuat(pos.data(), quat.data());
  const std::string text = ReadText(key);
  EXPECT_FALSE(BaseIsModelBase(chain, base));
  EXPECT_NE(text.find("is not the model's own root body pose"), std::string::npos) << text;
}

// Output that cannot be written: one line naming --keyframe and the path, exit code 2, nothing
// on stdout, nothing left behind.
TEST(CliKeyframe, UnwritablePathIsBadInput) {
  TempDir tmp;
  const std::string scenario = "'" + test::Source("scenarios/paper_2d.yaml") + "'";
  struct Case {
    std::string path, fragment;
  };
  const std::vector<Case> cases{
      {tmp / "missing/k.xml", "--keyframe: " + (tmp / "missing/k.xml") + ": folder " + (tmp / "missing") + " does not exist"},
      {tmp.path(), "--keyframe: " + tmp.path() + ": is a folder"},
      {"/proc/hyperfit-k.xml", "--keyframe: /proc/hyperfit-k.xml: cannot write"},
  };
  for (const Case& c : cases) {
    const Ran r = Hyperfit(tmp, "solve " + scenario + " --keyframe '" + c.path + "'");
    EXPECT_EQ(r.code, 2) << c.path;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(c.fragment), std::string::npos) << r.err;
    EXPECT_EQ(r.out, "");
  }
  EXPECT_TRUE(fs::is_empty(tmp.path()));
  EXPECT_FALSE(fs::exists("/proc/hyperfit-k.xml"));
}

// KeyframeXml on the insertion model (qpos: the slide first, then the 24 hinges): each hinge's
// value lands at its own qpos address, the slide stays at qpos0; a base at the model's own pose
// gets no base comment.
TEST(Keyframe, MapsHingesOntoTheirQposAddresses) {
  TempDir tmp;
  const MjModelPtr model = LoadModel(test::Source("models/scene_insertion.xml"));
  const Chain chain = Chain::FromModel(model.get(), "scene_insertion.xml");
  ASSERT_GE(chain.insertion_qpos_adr(), 0);
  ASSERT_EQ(model->nq, chain.joints() + 1);
  std::mt19937 rng(3);
  const std::vector<double> q = test::RandomQ(chain, rng);
  const std::string xml = KeyframeXml(model.get(), chain, q, "mapped", chain.model_base());
  EXPECT_EQ(xml.find("root body pose"), std::string::npos) << xml;
  WriteText(tmp / "k.xml", xml);
  const MjModelPtr m = LoadWithKeyframe(tmp, "scene_insertion.xml", "snake24_insertion.xml", "k.xml");
  ASSERT_EQ(m->nkey, model->nkey + 1);
  const int k = mj_name2id(m.get(), mjOBJ_KEY, "mapped");
  ASSERT_GE(k, 0);
  const double* key_qpos = m->key_qpos + k * m->nq;
  for (int i = 0; i < chain.joints(); ++i) EXPECT_TRUE(SameBits(key_qpos[chain.qpos_adr(i)], q[i])) << i;
  EXPECT_TRUE(SameBits(key_qpos[chain.insertion_qpos_adr()], model->qpos0[chain.insertion_qpos_adr()]));

  // a moved base is noted in a comment (no double hyphen inside it: still loads)
  Pose moved = chain.model_base();
  moved.p.x() -= 1.0;
  const std::string xml2 = KeyframeXml(model.get(), chain, q, "moved", moved);
  EXPECT_NE(xml2.find("is not the model's own root body pose"), std::string::npos);
  WriteText(tmp / "k2.xml", xml2);
  const MjModelPtr m2 = LoadWithKeyframe(tmp, "scene_insertion.xml", "snake24_insertion.xml", "k2.xml");
  EXPECT_GE(mj_name2id(m2.get(), mjOBJ_KEY, "moved"), 0);
  EXPECT_TRUE(BaseIsModelBase(chain, chain.model_base()));
  EXPECT_FALSE(BaseIsModelBase(chain, moved));
  // wrong sizes and non-finite values are refused
  EXPECT_THROW(KeyframeXml(model.get(), chain, std::vector<double>(3, 0.0), "x", moved), std::invalid_argument);
  std::vector<double> bad = q;
  bad[5] = std::nan("");
  EXPECT_THROW(KeyframeXml(model.get(), chain, bad, "x", moved), std::invalid_argument);
}

}  // namespace
}  // namespace hyperfit
