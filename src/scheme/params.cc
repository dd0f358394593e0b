#include "hyperfit/scheme/params.h"

#include <stdexcept>

#include "hyperfit/model/chain.h"  // kMaxModuleJoints

namespace hyperfit {
namespace {

void Require(bool ok, const std::string& key, const std::string& what) {
  if (!ok) throw std::invalid_argument(key + ": " + what);
}

}  // namespace

const char* ToString(Method m) {
  switch (m) {
    case Method::kModular: return "modular";
    case Method::kPaper: return "paper";
    case Method::kSingle: return "single";
    case Method::kFitOnly: return "fit-only";
    case Method::kWlnOnly: return "wln-only";
  }
  return "?";
}

Method ParseMethod(const std::string& s) {
  for (Method m : {Method::kModular, Method::kPaper, Method::kSingle, Method::kFitOnly, Method::kWlnOnly})
    if (s == ToString(m)) return m;
  throw std::invalid_argument("unknown method '" + s + "' (expected modular, paper, single, fit-only or wln-only)");
}

void FitParams::Check() const {
  Require(k >= 1 && k <= 6, "scheme.k", "must be an integer in [1, 6]");
  Require(commit >= 0 && commit <= k, "scheme.commit", "must be in [0, k] (0: k)");
  Require(std::isfinite(q_min) && std::isfinite(q_max) && q_min < q_max, "scheme.grid",
          "empty or inverted range: min_deg must be below max_deg");
  Require(std::isfinite(step) && step > 0, "scheme.grid.step_deg", "must be positive");
  // the grid tables hold every value of a joint: keep them to a sane size
  const double values = std::floor((q_max - q_min) / step + 1e-9) + 1;
  Require(values <= 10000, "scheme.grid.step_deg",
          std::to_string(static_cast<long long>(values)) + " grid values per joint (more than 10000)");
}

void WlnParams::Check() const {
  Require(max_iterations >= 1 && max_iterations <= 100000, "scheme.wln.iterations", "must be in [1, 100000]");
  Require(std::isfinite(tol_pos) && tol_pos > 0 && tol_pos <= 1, "scheme.wln.tol", "must be in (0, 1]");
  Require(std::isfinite(tol_rot) && tol_rot > 0 && tol_rot <= 1, "scheme.wln.tol", "must be in (0, 1]");
  Require(give_up_iteration >= 0 && std::isfinite(give_up_error) && give_up_error >= 0, "scheme.wln",
          "give-up iteration and error must be non-negative");
}

void RefineParams::Check() const {
  Require(iterations >= 0 && iterations <= 10000, "scheme.refine.iterations", "must be in [0, 10000]");
  Require(starts >= 0 && starts <= 10000, "scheme.refine.starts", "must be in [0, 10000]");
}

void CandidateParams::Check() const {
  Require(shifts >= 0 && shifts <= 20, "scheme.candidates.shifts", "must be in [0, 20]");
  Require(rolls >= 1 && rolls <= 72, "scheme.candidates.rolls", "must be in [1, 72]");
}

void SchemeParams::Check() const {
  Require(module_joints >= 1 && module_joints <= kMaxModuleJoints, "scheme.module_joints",
          "must be in [1, " + std::to_string(kMaxModuleJoints) + "]");
  Require(std::isfinite(epsilon) && epsilon > 0 && epsilon <= 100, "scheme.epsilon", "must be in (0, 100]");
  Require(threads >= 0 && threads <= 256, "scheme.threads", "must be in [0, 256] (0: every core)");
  fit.Check();
  wln.Check();
  refine.Check();
  candidates.Check();
  Require(fit.k <= module_joints, "scheme.k", "larger than a module (" + std::to_string(module_joints) + " joints)");
}

Pipeline PipelineOf(Method method) {
  //               single candidates fit    wln    bounded refine repair free_roll
  switch (method) {
    case Method::kModular: return {false, true, true, true, true, true, true, true};
    case Method::kPaper: return {false, false, true, true, false, false, false, false};
    case Method::kSingle: return {true, false, true, false, true, false, false, false};
    case Method::kFitOnly: return {false, false, true, false, true, false, false, false};
    case Method::kWlnOnly: return {false, false, false, true, true, false, false, false};
  }
  return {};
}

void UseEquationOneJunctions(SchemeParams* params) {
  params->candidates.survey = false;
  params->base_roll = false;
}

}  // namespace hyperfit
