// Shared helpers for the tests: paths, models and fixed-seed random configurations.
#pragma once

#include <random>
#include <string>
#include <vector>

#include "hyperfit/model/chain.h"
#include "hyperfit/model/mujoco_util.h"
#include "hyperfit/model/snake_generator.h"

namespace hyperfit::test {

inline std::string Source(const std::string& rel) { return std::string(HYPERFIT_SOURCE_DIR) + "/" + rel; }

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

}  // namespace hyperfit::test
