#include "hyperfit/scheme/params.h"

#include <sstream>
#include <stdexcept>

#include "hyperfit/model/chain.h"  // kMaxModuleJoints

namespace hyperfit {
namespace {

constexpr int kMinModuleJoints = 7;  // the six end constraints and one joint of redundancy

void Require(bool ok, const std::string& key, const std::string& what) {
  if (!ok) throw std::invalid_argument(key + ": " + what);
}

std::string Num(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

// "<key>: value <v> out of range [lo, hi]" ("(lo, hi]" with `open`) unless v lies in it; the
// value and the bounds in the key's unit (`unit`: its size in the value's, kDeg for a _deg key)
void RequireIn(double v, const std::string& key, double lo, double hi, bool open = false, double unit = 1) {
  const bool in = (open ? v > lo * unit : v >= lo * unit) && v <= hi * unit;
  Require(in, key, "value " + Num(v / unit) + " out of range " + (open ? "(" : "[") + Num(lo) + ", " + Num(hi) + "]");
}

}  // namespace

const char* ToString(Method m) {
  switch (m) {
    case Method::kModular: return "modular";
    case Method::kPaper: return "paper";
    case Method::kSingle: return "single";
    case Method::kFitOnly: return "fit-only";
    case Method::kWlnOnly: return "wln-only";
    case Method::kWholeBody: return "wholebody";
  }
  return "?";
}

Method ParseMethod(const std::string& s) {
  for (Method m : {Method::kModular, Method::kPaper, Method::kSingle, Method::kFitOnly, Method::kWlnOnly,
                   Method::kWholeBody})
    if (s == ToString(m)) return m;
  throw std::invalid_argument("unknown method '" + s +
                              "' (expected modular, paper, single, fit-only, wln-only or wholebody)");
}

void FitParams::Check() const {
  RequireIn(k, "scheme.k", 1, 6);
  Require(commit >= 0 && commit <= k, "scheme.commit",
          "value " + std::to_string(commit) + " out of range [0, k = " + std::to_string(k) + "] (0: k)");
  RequireIn(q_min, "scheme.grid.min_deg", -180, 180, false, kDeg);
  RequireIn(q_max, "scheme.grid.max_deg", -180, 180, false, kDeg);
  Require(q_min < q_max, "scheme.grid", "empty or inverted range: min_deg must be below max_deg");
  RequireIn(step, "scheme.grid.step_deg", 0, 360, true, kDeg);
  // the grid tables hold every value of a joint: keep them to a sane size
  const double values = std::floor((q_max - q_min) / step + 1e-9) + 1;
  Require(values <= 10000, "scheme.grid.step_deg",
          std::to_string(static_cast<long long>(values)) + " grid values per joint (more than 10000)");
}

void WlnParams::Check() const {
  RequireIn(max_iterations, "scheme.wln.iterations", 1, 100000);
  RequireIn(tol_pos, "scheme.wln.tol", 0, 1, true);
  RequireIn(tol_rot, "scheme.wln.tol", 0, 1, true);
  Require(give_up_iteration >= 0 && std::isfinite(give_up_error) && give_up_error >= 0, "scheme.wln",
          "give-up iteration and error must be non-negative");
}

void RefineParams::Check() const {
  RequireIn(iterations, "scheme.refine.iterations", 0, 10000);
  RequireIn(starts, "scheme.refine.starts", 0, 10000);
}

void CandidateParams::Check() const {
  RequireIn(shifts, "scheme.candidates.shifts", 0, 20);
  RequireIn(rolls, "scheme.candidates.rolls", 1, 72);
}

void SchemeParams::Check() const {
  RequireIn(module_joints, "scheme.module_joints", kMinModuleJoints, kMaxModuleJoints);
  RequireIn(epsilon, "scheme.epsilon", 0, 100, true);
  RequireIn(threads, "scheme.threads", 0, 256);
  fit.Check();
  wln.Check();
  refine.Check();
  candidates.Check();
  Require(fit.k <= module_joints, "scheme.k", "larger than a module (" + std::to_string(module_joints) + " joints)");
}

Pipeline PipelineOf(Method method) {
  //               single candidates fit    wln    bounded refine repair free_roll wholebody
  switch (method) {
    case Method::kModular: return {false, true, true, true, true, true, true, true};
    case Method::kPaper: return {false, false, true, true, false, false, false, false};
    case Method::kSingle: return {true, false, true, false, true, false, false, false};
    case Method::kFitOnly: return {false, false, true, false, true, false, false, false};
    case Method::kWlnOnly: return {false, false, false, true, true, false, false, false};
    case Method::kWholeBody: return {false, false, true, false, true, false, false, false, true};
  }
  return {};
}

void UseEquationOneJunctions(SchemeParams* params) {
  params->candidates.survey = false;
  params->base_roll = false;
}

}  // namespace hyperfit
