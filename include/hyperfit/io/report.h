// JSON reports and atomic file output.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "hyperfit/scheme/scheme.h"

namespace hyperfit {

using Json = nlohmann::ordered_json;

/// The solver report `hyperfit solve` prints: q, base, per-module results, shape, tip, times.
/// Without `timings`, none of SolveTimings' values (they change from run to run): the same
/// solve gives the same report, byte for byte (as a committed summary.json needs).
Json SolveReport(const SchemeResult& r, const Chain& chain, bool timings = true);

/// The wall- and CPU-time parts of SolveReport, under the same keys: "time" and each load's
/// "cpu_seconds" ({"time": {...}, "load": {"main": {"cpu_seconds"}, "modules": [...]}}).
Json SolveTimings(const SchemeResult& r);

/// Writes `text` to `path` atomically (a temporary file in the same folder, then rename).
/// Throws std::runtime_error "<path>: cannot write: <reason>"; never leaves a partial file.
void WriteFileAtomic(const std::string& path, const std::string& text);

/// Creates `dir` (and parents); throws std::runtime_error naming it if impossible.
void MakeDirs(const std::string& dir);

}  // namespace hyperfit
