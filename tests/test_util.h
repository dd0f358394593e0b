// Shared helpers for the tests: paths, models and fixed-seed random configurations.
#pragma once

#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "hyperfit/curve/backbone.h"
#include "hyperfit/model/chain.h"
#include "hyperfit/model/mujoco_util.h"
#include "hyperfit/model/pose.h"
#include "hyperfit/model/snake_generator.h"
#include "hyperfit/scheme/params.h"

namespace hyperfit::test {

inline std::string Source(const std::string& rel) { return std::string(HYPERFIT_SOURCE_DIR) + "/" + rel; }

/// A fresh temporary folder, removed with everything in it at the end of its scope.
class TempDir {
 public:
  TempDir() {
    char tmpl[] = "/tmp/hyperfit_test_XXXXXX";
    if (!mkdtemp(tmpl)) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// The paper's curves (sections 3.3 and 3.4): the control points of the degree-6 Béziers.
inline const std::vector<Eigen::Vector3d> kPaper2d = {{0, 0, 0},   {8, 6, 0},   {12, 0, 0},  {12, -6, 0},
                                                      {4, -12, 0}, {4, -18, 0}, {12, -24, 0}};
inline const std::vector<Eigen::Vector3d> kPaper3d = {{0, 0, 0},  {12, -6, 0},  {16, -12, 0}, {8, -18, 2},
                                                      {8, -24, 2}, {12, -18, 4}, {22, -12, 6}};

/// The paper's 3-D curve with its control points swaying: tick i of a 200 Hz control loop.
inline Backbone SwayingCurve(int tick) {
  std::vector<Eigen::Vector3d> c = kPaper3d;
  const double t = tick / 200.0;
  for (size_t k = 1; k < c.size(); ++k)
    c[k] += 0.8 * Eigen::Vector3d(std::sin(2 * M_PI * 0.5 * t + k), std::cos(2 * M_PI * 0.4 * t + 2 * k),
                                  0.5 * std::sin(2 * M_PI * 0.3 * t));
  return BezierBackbone(c, 0.02);
}

/// The scheme's settings for a bolted base (its roll not the main controller's to choose), on
/// `threads` threads: the control loop's.
/// The fixed-junction scheme's settings (Method::kModular): what the tests of its stages use.
inline SchemeParams ModularParams() {
  SchemeParams sp;
  sp.method = Method::kModular;
  return sp;
}

/// The fixed-junction scheme on `threads` threads, the base roll fixed.
inline SchemeParams BoltedParams(int threads) {
  SchemeParams sp = ModularParams();
  sp.threads = threads;
  sp.base_roll = false;
  return sp;
}

/// The shipped 24-joint snake's chain.
inline Chain Snake24() {
  static MjModelPtr m = LoadModel(Source("models/snake24.xml"));
  return Chain::FromModel(m.get(), "snake24.xml");
}

/// A helix about the 96-joint snake whose pitch breathes between 3 and 5 at 0.25 Hz: tick i of
/// a 200 Hz control loop.
inline Backbone BreathingHelix(int tick) {
  const double pitch = 4 + std::sin(2 * M_PI * 0.25 * tick / 200.0);
  const double length = 96 * 1.5 + 0.75;
  return HelixBackbone(6, pitch, length / std::hypot(2 * M_PI * 6, pitch), Eigen::Vector3d::Zero(), 0.02);
}

/// The base at a curve's start, its x axis along the start tangent.
inline Pose TangentBase(const Backbone& b) {
  Pose X;
  X.p = b.point(0);
  X.R = MinimalRotation(Eigen::Vector3d::UnitX(), b.tangent(0));
  return X;
}

/// Uniform random joint angles within the limits, scaled by `scale`, fixed seed.
inline std::vector<double> RandomQ(const Chain& c, std::mt19937& rng, double scale = 1.0) {
  std::vector<double> q(c.joints());
  for (int i = 0; i < c.joints(); ++i) {
    std::uniform_real_distribution<double> u(scale * c.lower(i), scale * c.upper(i));
    q[i] = u(rng);
  }
  return q;
}

/// A generated snake model with the given pattern.
inline MjModelPtr Snake(const std::string& pattern, int joints = 24, int module = 8) {
  SnakeSpec s;
  s.pattern = pattern;
  s.joints = joints;
  s.module_joints = module;
  s.name = "test_" + pattern;
  return LoadModelFromString(SnakeXml(s));
}

/// A generated 96-joint yaw/pitch snake: 12 modules of 8, so that a control tick solves them
/// in two runs.
inline Chain Snake96() {
  static MjModelPtr m = Snake("yaw-pitch", 96);
  return Chain::FromModel(m.get(), "test_yaw-pitch");
}

}  // namespace hyperfit::test
