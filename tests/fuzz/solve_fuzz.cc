// libFuzzer target: curve -> segmentation -> solve on arbitrary Bézier control points, on the
// 24-joint snake (models/snake24.xml), as `hyperfit solve` runs it. Every input must either be
// rejected with std::invalid_argument (a curve the app would refuse: BezierBackbone's checks,
// shorter than one module) or give a result with finite joint angles inside the joint limits,
// finite metrics and a status for every module. Anything else is a finding.
//
// Input: byte 0: number of control points (2 + b % 7); byte 1: bits 0-1 method (modular,
// paper, fit-only, wln-only), bits 2-3 k - 1 (1..4), bit 4: raw doubles; then the control
// points: raw: 8 bytes per coordinate (any double, NaN and Inf included); otherwise 2 bytes
// per coordinate, a signed fixed-point value in [-64, 64). Missing bytes read as zero.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <stdexcept>
#include <vector>

#include "fuzz_util.h"
#include "hyperfit/model/mujoco_util.h"
#include "hyperfit/scheme/scheme.h"

namespace {

const hyperfit::Chain& Snake24() {
  static const hyperfit::Chain chain = [] {
    hyperfit::MjModelPtr m = hyperfit::LoadModel(std::string(HYPERFIT_SOURCE_DIR) + "/models/snake24.xml");
    return hyperfit::Chain::FromModel(m.get(), "snake24.xml");
  }();
  return chain;
}

struct Bytes {
  const uint8_t* data;
  size_t size, at = 0;
  uint8_t Next() { return at < size ? data[at++] : 0; }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  hyperfit::InstallMujocoHandlers();
  Bytes in{data, size};
  const int n = 2 + in.Next() % 7;
  const uint8_t flags = in.Next();
  const hyperfit::Method methods[] = {hyperfit::Method::kModular, hyperfit::Method::kPaper, hyperfit::Method::kFitOnly, hyperfit::Method::kWlnOnly};
  hyperfit::SchemeParams params;
  params.method = methods[flags & 3];
  params.fit.k = 1 + ((flags >> 2) & 3);
  params.threads = 1;
  const bool raw = (flags >> 4) & 1;
  std::vector<Eigen::Vector3d> control(n);
  for (Eigen::Vector3d& p : control)
    for (int c = 0; c < 3; ++c) {
      if (raw) {
        uint8_t b[8];
        for (uint8_t& x : b) x = in.Next();
        std::memcpy(&p[c], b, 8);
      } else {
        const int16_t v = static_cast<int16_t>(in.Next() | (in.Next() << 8));
        p[c] = v / 512.0;
      }
    }

  const hyperfit::Chain& chain = Snake24();
  hyperfit::Backbone curve;
  try {
    curve = hyperfit::BezierBackbone(control, 0.04);
  } catch (const std::invalid_argument&) {
    return 0;  // rejected with a message: fine
  }
  HF_FUZZ_CHECK(std::isfinite(curve.length()) && curve.size() >= 2, "curve of length %g", curve.length());
  for (int i = 0; i < curve.size(); ++i)
    HF_FUZZ_CHECK(curve.point(i).allFinite() && curve.tangent(i).allFinite(), "non-finite curve point %d", i);
  if (curve.length() < chain.Sub(0, params.module_joints).length() - params.epsilon) return 0;  // the app refuses it
  if (curve.length() > 1e4) return 0;  // the app's point-count limit (length / spacing)

  hyperfit::Pose base;
  base.p = curve.point(0);
  base.R = hyperfit::MinimalRotation(Eigen::Vector3d::UnitX(), curve.tangent(0));
  hyperfit::Scheme scheme(chain, params);
  hyperfit::SchemeResult r;
  try {
    r = scheme.Solve(curve, base);
  } catch (const std::invalid_argument&) {
    return 0;
  }
  HF_FUZZ_CHECK(static_cast<int>(r.q.size()) == chain.joints(), "q has %zu values", r.q.size());
  for (int i = 0; i < chain.joints(); ++i) {
    HF_FUZZ_CHECK(std::isfinite(r.q[i]), "q[%d] = %g", i, r.q[i]);
    HF_FUZZ_CHECK(r.q[i] >= chain.lower(i) - 1e-9 && r.q[i] <= chain.upper(i) + 1e-9, "q[%d] = %g outside [%g, %g]", i,
                  r.q[i], chain.lower(i), chain.upper(i));
  }
  HF_FUZZ_CHECK(std::isfinite(r.tip_error) && std::isfinite(r.tip_angle_error), "tip error %g", r.tip_error);
  HF_FUZZ_CHECK(std::isfinite(r.shape.rms) && std::isfinite(r.shape.max) && std::isfinite(r.shape.frechet),
                "shape rms %g", r.shape.rms);
  for (size_t j = 0; j < r.modules.size(); ++j) {
    const hyperfit::ModuleReport& m = r.modules[j];
    HF_FUZZ_CHECK(std::isfinite(m.junction_pos_error) && std::isfinite(m.junction_rot_error), "module %zu junction", j);
    HF_FUZZ_CHECK(m.solution.status != hyperfit::SolveStatus::kFailed, "module %zu failed: %s", j, m.solution.message.c_str());
    HF_FUZZ_CHECK(std::isfinite(m.solution.pos_error) && std::isfinite(m.solution.rot_error), "module %zu errors", j);
  }
  return 0;
}
