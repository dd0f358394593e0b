#include "scheme/types.h"

#include <stdexcept>

namespace hf {

const char* ToString(SolveStatus s) {
  switch (s) {
    case SolveStatus::kConverged: return "converged";
    case SolveStatus::kMaxIterations: return "max_iterations";
    case SolveStatus::kUnreachable: return "unreachable";
    case SolveStatus::kSingular: return "singular";
    case SolveStatus::kNotRun: return "not_run";
    case SolveStatus::kFailed: return "failed";
  }
  return "?";
}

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

const char* ToString(ModuleKind k) {
  switch (k) {
    case ModuleKind::kFull: return "full";
    case ModuleKind::kPartial: return "partial";
    case ModuleKind::kUncontrolled: return "uncontrolled";
  }
  return "?";
}

}  // namespace hf
