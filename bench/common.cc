#include "common.h"

#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <thread>

#include "model/snake_generator.h"

namespace hf::bench {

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

const Problem& HelixSnake(int joints) {
  static std::map<int, std::unique_ptr<Problem>> cache;
  static std::mutex mutex;
  std::lock_guard<std::mutex> lock(mutex);
  auto& slot = cache[joints];
  if (!slot) {
    auto p = std::make_unique<Problem>();
    SnakeSpec spec;
    spec.joints = joints;
    spec.module_joints = 8;
    spec.name = "snake" + std::to_string(joints);
    p->name = spec.name;
    p->model = LoadModelFromString(SnakeXml(spec));
    p->chain = Chain::FromModel(p->model.get(), spec.name);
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

}  // namespace hf::bench
