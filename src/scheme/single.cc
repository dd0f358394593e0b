// The single controller (the paper's heavy baseline): one grid fit of every joint along the
// whole curve, a configuration of the pipeline beside the modular one.
#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <string>

#include "hyperfit/scheme/scheme.h"
#include "wall_clock.h"

namespace hyperfit {

SchemeResult Scheme::SolveSingle(const Backbone& curve, const Pose& X_WB) {
  const auto t0 = std::chrono::steady_clock::now();
  SchemeResult r;
  r.method = params_.method;
  r.base = X_WB;
  MainClock main(&r.load.main);
  main.Start();
  r.segmentation = Segment(chain_, curve, X_WB, params_);  // for the report: Eq. 1's modules
  const Segmentation& seg = r.segmentation;
  main.Stop();
  const int n = chain_.joints();
  if (n > kMaxModuleJoints)
    throw std::invalid_argument("method single fits all " + std::to_string(n) +
                                " joints as one controller: at most " + std::to_string(kMaxModuleJoints) +
                                " joints are supported");
  // one controller fits every joint along the whole covered curve (a curve shorter than the
  // robot: the links it covers, the rest straight)
  const double cpu0 = ThreadCpuSeconds();
  const int last = std::min(curve.size() - 1, curve.IndexAtArc(chain_.length()) + 1);
  const int fitted = chain_.JointsCovering(curve.arc(last) - curve.arc(0));
  r.q.assign(n, 0.0);
  GridFitter fitter;
  const FitStats fs = fitter.Fit(chain_, curve, 0, last, seg.frames[0], params_.fit, r.q.data(), fitted);
  Load single;
  single.cpu_seconds = ThreadCpuSeconds() - cpu0;
  single.evaluations = fs.evaluations;
  r.load.modules = {single};
  r.solve_seconds = Since(t0);
  const int nm = params_.module_joints;
  const int m = static_cast<int>(seg.kinds.size());
  r.modules.resize(m);
  for (int j = 0; j < m; ++j) {
    ModuleReport& mr = r.modules[j];
    mr.kind = seg.kinds[j];
    mr.first_joint = j * nm;
    mr.segment_length = seg.segment_length[j];
    mr.solution.index = j;
    mr.solution.q = Eigen::Map<const Eigen::VectorXd>(r.q.data() + j * nm, nm);
    mr.solution.q_fit = mr.solution.q;
  }
  r.modules[0].solution.fit_cost = fs.cost;
  r.modules[0].solution.load = single;
  for (const auto& l : PaperJunctions(seg)) r.junctions.push_back(l[0]);
  r.seconds = Since(t0);
  r.all_met = MeasureJunctions(chain_, r.base, r.q, curve, r.junctions, false, &r.modules, &r.tip_error, &r.tip_angle_error);
  const int controlled = seg.controlled();
  r.shape = MeasureShape(chain_, r.base, r.q.data(), curve, seg.covered_length, std::min(n, controlled * nm));
  return r;
}

}  // namespace hyperfit
