#include "hyperfit/scheme/segment.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hyperfit {
namespace {

Pose Rolled(const Pose& F, double roll) {
  Pose X = F;
  X.R = F.R * AxisRotation(Eigen::Vector3d::UnitX(), roll);
  return X;
}

}  // namespace

Segmentation Segment(const Chain& chain, const Backbone& curve, const Pose& X_WB, const SchemeParams& params) {
  const int n = chain.joints();
  const int nm = params.module_joints;
  if (nm < 1 || n % nm != 0)
    throw std::invalid_argument("modules of " + std::to_string(nm) + " joints do not tile a chain of " +
                                std::to_string(n) + " joints");
  if (nm > kMaxModuleJoints)
    throw std::invalid_argument("modules of " + std::to_string(nm) + " joints exceed the maximum of " +
                                std::to_string(kMaxModuleJoints));
  const int m = n / nm;
  const double max_spacing = curve.max_spacing();
  if (max_spacing > params.epsilon)
    throw std::invalid_argument("curve point spacing " + std::to_string(max_spacing) + " exceeds epsilon " +
                                std::to_string(params.epsilon) + ": no segment end within epsilon can be found");

  Segmentation seg;
  Pose F = X_WB * chain.root_offset();
  seg.frames.push_back(F);
  int start = 0;
  bool ended = false;
  for (int j = 0; j < m; ++j) {
    if (ended || start >= curve.size() - 1) {
      // beyond the curve: uncontrolled, frame j repeats frame j-1 and is never a target
      ended = true;
      seg.kinds.push_back(ModuleKind::kUncontrolled);
      seg.end_index.push_back(-1);
      seg.segment_length.push_back(0);
      seg.frames.push_back(F);
      continue;
    }
    // Eq. 1: the last point whose arc from the segment start stays within the module length
    const double lm = chain.Sub(j * nm, nm).length();
    int end = std::max(curve.IndexAtArc(curve.arc(start) + lm), start + 1);
    if (curve.arc(end) - curve.arc(start) > lm + 1e-12) end = std::max(start + 1, end - 1);
    const double len = curve.arc(end) - curve.arc(start);
    const bool full = lm - len <= params.epsilon;
    seg.kinds.push_back(full ? ModuleKind::kFull : ModuleKind::kPartial);
    seg.end_index.push_back(end);
    seg.segment_length.push_back(len);
    seg.covered_length = curve.arc(end);
    // frame j: minimal rotation of frame j-1 taking its x axis onto the end tangent
    F = NextFrame(curve, F, end);
    seg.frames.push_back(F);
    if (full) {
      ++seg.controlled_modules;
      ++seg.full;
      seg.tip_min_arc += lm - params.epsilon;
    } else {
      seg.partial = true;
      ended = true;
    }
    start = end;
  }
  seg.ignored_length = curve.length() - seg.covered_length;
  return seg;
}

Pose NextFrame(const Backbone& curve, const Pose& prev, int index) {
  Pose F;
  F.R = MinimalRotation(prev.R.col(0), curve.tangent(index)) * prev.R;
  F.p = curve.point(index);
  return F;
}

Layers PaperJunctions(const Segmentation& seg) {
  Layers layers(seg.full + 1);
  layers[0].push_back({0, seg.frames[0]});
  for (int j = 1; j <= seg.full; ++j) layers[j].push_back({seg.end_index[j - 1], seg.frames[j]});
  return layers;
}

Layers CandidateFrames(const Backbone& curve, const Segmentation& seg, const std::vector<LayerSpec>& spec) {
  Layers layers(seg.full + 1);
  for (int j = 0; j <= seg.full; ++j) {
    const int eq1 = j == 0 ? 0 : seg.end_index[j - 1];
    const int prev = j <= 1 ? 0 : seg.end_index[j - 2];
    const bool tip = j == seg.full && !seg.partial;
    const int next = j == 0 ? 0 : tip ? curve.size() - 1 : seg.end_index[j];
    for (int i : spec[j].points) {
      const bool ok = j == 0 ? i == 0
                             : (i == eq1 || (i > prev + 1 && i < next && i < curve.size() - 1 &&
                                             !(tip && curve.arc(i) < seg.tip_min_arc - 1e-12)));
      if (!ok) continue;
      const Pose F = j == 0 ? seg.frames[0] : NextFrame(curve, seg.frames[j - 1], i);
      for (double r : spec[j].rolls) layers[j].push_back({i, Rolled(F, r)});
    }
    if (layers[j].empty()) layers[j].push_back({eq1, seg.frames[j]});
  }
  return layers;
}

double RollOf(const Backbone& curve, const Segmentation& seg, int j, const EndFrame& e) {
  const Pose F = j == 0 ? seg.frames[0] : NextFrame(curve, seg.frames[j - 1], e.index);
  const Eigen::Matrix3d D = F.R.transpose() * e.frame.R;  // a rotation about x
  const double roll = std::atan2(D(2, 1), D(1, 1));
  return roll < -1e-12 ? roll + 2 * M_PI : std::max(roll, 0.0);
}

ModuleTask MakeTask(const Chain& chain, const Backbone& curve, const Segmentation& seg, const Layers& layers, int j,
                    int module_joints, const ModuleSettings& settings) {
  ModuleTask t;
  t.index = j;
  t.kind = seg.kinds[j];
  t.chain = chain.Sub(j * module_joints, module_joints);
  t.settings = settings;
  if (t.kind == ModuleKind::kUncontrolled) return t;
  // the stretch: from the earliest start to the latest end (a partial module: the curve's end)
  const std::vector<EndFrame>& starts = layers[j];
  int lo = curve.size() - 1, hi = 0;
  for (const EndFrame& e : starts) lo = std::min(lo, e.index);
  if (t.kind == ModuleKind::kFull) {
    for (const EndFrame& e : layers[j + 1]) hi = std::max(hi, e.index);
  } else {
    hi = curve.size() - 1;
  }
  t.stretch = curve.Slice(lo, hi);
  for (EndFrame e : starts) {
    e.index -= lo;
    t.starts.push_back(e);
  }
  if (t.kind == ModuleKind::kFull)
    for (EndFrame e : layers[j + 1]) {
      e.index -= lo;
      t.ends.push_back(e);
    }
  return t;
}

ModuleTask Narrow(const ModuleTask& task, int start, int end, const ModuleVector& q_fit, const ModuleVector& q_seed) {
  ModuleTask t = task;
  if (task.kind == ModuleKind::kUncontrolled) return t;
  // the stretch narrowed to the segment between the two frames
  const int lo = task.starts[start].index;
  const int hi = end >= 0 ? task.ends[end].index : task.stretch.size() - 1;
  t.stretch = task.stretch.Slice(lo, hi);
  t.starts = {{0, task.starts[start].frame}};
  t.start_fits.clear();  // a solve's fit is q_fit
  t.ends.clear();
  if (end >= 0) t.ends.push_back({hi - lo, task.ends[end].frame});
  t.q_fit = q_fit;
  t.q_seed = q_seed;
  return t;
}

}  // namespace hyperfit
