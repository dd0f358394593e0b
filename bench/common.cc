#include "common.h"

#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "hyperfit/model/snake_generator.h"

namespace hyperfit::bench {
namespace {
constexpr int kMaxMjcfJoints = 96;
}  // namespace

const Problem& Paper(int curve) {
  static std::map<int, std::unique_ptr<Problem>> cache;
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  auto& slot = cache[curve];
  if (!slot) {
    auto p = std::make_unique<Problem>();
    p->name = curve == 2 ? "paper_2d" : "paper_3d";
    p->scenario = LoadScenario(std::string(HYPERFIT_SOURCE_DIR) + "/scenarios/" + p->name + ".yaml");
    p->model = LoadModel(p->scenario.model);
    p->chain = Chain::FromModel(p->model.get(), p->scenario.model);
    p->curve = BuildCurve(p->scenario);
    p->base = BuildBase(p->scenario, p->curve, p->chain.model_base());
    slot = std::move(p);
  }
  return *slot;
}

double CheckConcat() {
  // two generated 48-joint snakes joined vs the generated 96-joint snake
  auto chain = [](int n) {
    SnakeSpec spec;
    spec.joints = n;
    spec.module_joints = 8;
    MjModelPtr m = LoadModelFromString(SnakeXml(spec));
    return Chain::FromModel(m.get(), "check");
  };
  const Chain a = chain(48), b = chain(96);
  const Chain c = Chain::Concat(a, a.Sub(0, 48));
  double err = 0;
  for (int i = 0; i < 96; ++i) {
    err = std::max(err, (c.axis(i) - b.axis(i)).norm());
    err = std::max(err, (c.link(i).p - b.link(i).p).norm());
    err = std::max(err, (c.link(i).R - b.link(i).R).norm());
    err = std::max(err, std::abs(c.lower(i) - b.lower(i)) + std::abs(c.upper(i) - b.upper(i)));
  }
  return err;
}

const Problem& HelixSnake(int joints) {
  static std::map<int, std::unique_ptr<Problem>> cache;
  static std::recursive_mutex mutex;
  std::lock_guard<std::recursive_mutex> lock(mutex);
  auto& slot = cache[joints];
  if (!slot) {
    auto p = std::make_unique<Problem>();
    SnakeSpec spec;
    spec.module_joints = 8;
    spec.name = "snake" + std::to_string(joints);
    p->name = spec.name;
    if (joints <= kMaxMjcfJoints) {
      spec.joints = joints;
      p->model = LoadModelFromString(SnakeXml(spec));
      p->chain = Chain::FromModel(p->model.get(), spec.name);
    } else {
      // MuJoCo 2.2.2's XML parser limits nesting to 100 elements: longer robots are generated
      // 96-joint snakes joined end to end (CheckConcat shows that this is the generator's robot)
      const Chain& part = HelixSnake(kMaxMjcfJoints).chain;
      if (joints % kMaxMjcfJoints != 0) throw std::invalid_argument("HelixSnake: joints must be a multiple of 96");
      Chain c = part;
      for (int i = kMaxMjcfJoints; i < joints; i += kMaxMjcfJoints) c = Chain::Concat(c, part.Sub(0, kMaxMjcfJoints));
      p->chain = c;
    }
    // a helix of radius 6 and pitch 4 (curvature ~1/6.1: about 14 degrees per link) whose
    // length is the robot's plus half a link
    const double radius = 6, pitch = 4;
    const double per_turn = std::hypot(2 * M_PI * radius, pitch);
    const double length = p->chain.length() + 0.5 * spec.link_length;
    p->curve = HelixBackbone(radius, pitch, length / per_turn, Eigen::Vector3d::Zero(), 0.02);
    p->base.p = p->curve.point(0);
    p->base.R = MinimalRotation(Eigen::Vector3d::UnitX(), p->curve.tangent(0));
    slot = std::move(p);
  }
  return *slot;
}

SchemeParams PaperParams(Method method, int k, int threads, int module_joints) {
  SchemeParams p = Paper(2).scenario.scheme;
  p.method = method;
  p.fit.k = k;
  p.threads = threads;
  p.module_joints = module_joints;
  return p;
}

int Cores() {
  const unsigned h = std::thread::hardware_concurrency();
  return h ? static_cast<int>(h) : 1;
}

}  // namespace hyperfit::bench
