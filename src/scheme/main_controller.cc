#include "scheme/main_controller.h"

#include <stdexcept>

namespace hf {

Segmentation Segment(const Chain& chain, const Backbone& curve, const Pose& X_WB, const SchemeParams& params,
                     bool segments) {
  const int n = chain.joints();
  const int nm = params.module_joints;
  if (nm < 1 || n % nm != 0)
    throw std::invalid_argument("modules of " + std::to_string(nm) + " joints do not tile a chain of " +
                                std::to_string(n) + " joints");
  if (nm > kMaxModuleJoints)
    throw std::invalid_argument("modules of " + std::to_string(nm) + " joints exceed the maximum of " +
                                std::to_string(kMaxModuleJoints));
  const int m = n / nm;
  double max_spacing = 0;
  for (int i = 0; i + 1 < curve.size(); ++i) max_spacing = std::max(max_spacing, curve.arc(i + 1) - curve.arc(i));
  if (max_spacing > params.epsilon)
    throw std::invalid_argument("curve point spacing " + std::to_string(max_spacing) + " exceeds epsilon " +
                                std::to_string(params.epsilon) + ": no segment end within epsilon can be found");

  Segmentation seg;
  Pose F = X_WB * chain.root_offset();
  seg.frames.push_back(F);
  int start = 0;
  bool ended = false;
  for (int j = 0; j < m; ++j) {
    ModuleTask t;
    t.index = j;
    t.first_joint = j * nm;
    t.chain = chain.Sub(j * nm, nm);
    const double lm = t.chain.length();
    if (ended || start >= curve.size() - 1) {
      t.kind = ModuleKind::kUncontrolled;
      ended = true;
      seg.end_index.push_back(-1);
      seg.segment_length.push_back(0);
      seg.frames.push_back(F);  // uncontrolled: frame j repeats frame j-1 and is never a target
      seg.tasks.push_back(std::move(t));
      continue;
    }
    // Eq. 1: the last point whose arc from the segment start stays within the module length
    int end = curve.IndexAtArc(curve.arc(start) + lm);
    end = std::max(end, start + 1);
    const double len = curve.arc(end) - curve.arc(start);
    if (len > lm + 1e-12) end = std::max(start + 1, end - 1);
    const double seg_len = curve.arc(end) - curve.arc(start);
    t.kind = (lm - seg_len <= params.epsilon) ? ModuleKind::kFull : ModuleKind::kPartial;
    // frame j: minimal rotation of frame j-1 taking its x axis onto the end tangent
    const Pose Fj = NextFrame(curve, F, end);
    const Pose X_base = F.Inverse();
    if (segments) t.segment = curve.Slice(start, end).Transformed(X_base);
    t.target = X_base * Fj;
    seg.end_index.push_back(end);
    seg.segment_length.push_back(seg_len);
    seg.covered_length = curve.arc(end);
    if (t.kind == ModuleKind::kFull) ++seg.controlled_modules;
    else ended = true;
    seg.frames.push_back(Fj);
    seg.tasks.push_back(std::move(t));
    F = Fj;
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

void SetJunctions(const Backbone& curve, const std::vector<int>& end_index, const std::vector<Pose>& frames,
                  Segmentation* seg) {
  for (size_t j = 0; j < seg->tasks.size(); ++j) {
    const ModuleTask& t = seg->tasks[j];
    if (t.kind == ModuleKind::kUncontrolled) {
      seg->frames[j + 1] = seg->frames[j];  // never a target
      continue;
    }
    seg->frames[j] = frames[j];
    if (t.kind == ModuleKind::kFull) {
      seg->end_index[j] = end_index[j];
      seg->frames[j + 1] = frames[j + 1];
    } else {  // partial: same end point, its base may have moved
      seg->frames[j + 1] = NextFrame(curve, frames[j], seg->end_index[j]);
    }
  }
  BuildSegments(curve, seg);
}

void BuildSegments(const Backbone& curve, Segmentation* seg) {
  for (size_t j = 0; j < seg->tasks.size(); ++j) {
    ModuleTask& t = seg->tasks[j];
    if (t.kind == ModuleKind::kUncontrolled) continue;
    const int start = j == 0 ? 0 : seg->end_index[j - 1];
    seg->segment_length[j] = curve.arc(seg->end_index[j]) - curve.arc(start);
    RebaseTask(curve, *seg, seg->frames[j], &t);
  }
}

void RebaseTask(const Backbone& curve, const Segmentation& seg, const Pose& X_W_base, ModuleTask* task) {
  const int j = task->index;
  const int start = j == 0 ? 0 : seg.end_index[j - 1];
  const int end = seg.end_index[j];
  const Pose X_base = X_W_base.Inverse();
  task->segment = curve.Slice(start, end).Transformed(X_base);
  task->target = X_base * seg.frames[j + 1];
}

}  // namespace hf
