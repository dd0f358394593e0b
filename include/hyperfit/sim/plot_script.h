// Error plots drawn by scripts/plot_log.py (matplotlib), run as a separate process.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace hyperfit {

/// The plot cannot be made on this machine: no Python 3, no matplotlib, or no plot script.
class PlotUnavailable : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The Python interpreter that runs the plot script: $HYPERFIT_PYTHON if set, else the one
/// found when hyperfit was configured (Debian: /usr/bin/python3).
std::string PlotPython();

/// The plot script: $HYPERFIT_PLOT_SCRIPT if set, else scripts/plot_log.py of the source tree.
std::string PlotScript();

/// Writes `out_png`, the errors of one run's log against time (log axis, decade ticks), marked
/// from `summary_json` (the end of the move, tip moves, the settling tolerance; may be empty).
/// Throws PlotUnavailable if the interpreter, matplotlib or the script is missing, and
/// std::runtime_error with the script's one-line message for any other failure.
void PlotRunErrors(const std::string& log_csv, const std::string& summary_json, const std::string& title,
                   const std::string& out_png);

/// Writes `out_png`, two runs' logs overlaid (a solid, b dashed); throws as PlotRunErrors.
void PlotCompareErrors(const std::string& a_csv, const std::string& b_csv, const std::string& out_png);

}  // namespace hyperfit
