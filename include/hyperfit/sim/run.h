// A whole `hyperfit run`: simulate a solved scenario, then write its tracking log, summary,
// frames, final picture, error plot and video into one output folder, all or nothing.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "hyperfit/io/report.h"
#include "hyperfit/io/scenario.h"
#include "hyperfit/scheme/scheme.h"
#include "hyperfit/sim/control_loop.h"
#include "hyperfit/sim/simulation.h"

namespace hyperfit {

/// What and where to write.
struct RunOptions {
  std::string out_dir;          // output folder (created if missing)
  bool render = true;           // frames, final.png, errors.png, video.mp4 (if render is built)
  bool progress = false;        // a progress line on stderr
  double solve_seconds = -1;    // wall time of the solve (< 0: the result's own)
  // a moving run's extra log columns (e.g. the MPI executor's per-tick counters): extra_row()
  // is called once per tick, after its solve
  std::vector<std::string> extra_columns;
  std::function<std::vector<double>()> extra_row;
  // called with the log, summary.json and timing.json just before they are written
  std::function<void(const SimLog& log, Json* summary, Json* timing)> extend;
};

/// The outcome of a run.
struct RunOutcome {
  bool diverged = false;
  Json summary;                 // what summary.json holds (no wall times: a rerun gives the same)
  Json timing;                  // what timing.json holds: the run's wall and CPU times
  SimLog log;
  std::string out_dir;
  int frames = 0;               // PNG frames written
  bool rendered = false;        // render outputs were written
  std::string note;             // e.g. why no video was made (empty if none)
};

/// True if this build can render (hyperfit_render was linked).
bool RenderAvailable();

/// Simulates `result` (solved for `scenario` on `model`/`chain` along `curve`) and writes into
/// opt.out_dir: log.csv, summary.json, timing.json and, when rendering, frames/frame_%05d.png,
/// final.png, errors.png and video.mp4 (ffmpeg and render.video). summary.json holds nothing
/// measured against the clock (the same run writes the same file); timing.json holds the solve's
/// times and CPU seconds, the simulation's and rendering's wall times, under the summary's keys.
/// Everything is written into a hidden staging folder inside out_dir and moved into place only
/// when the run is complete; on an exception nothing new is left behind (the staging folder is
/// removed). A diverged run still writes its outputs (status "diverged"). Throws
/// std::runtime_error naming the path for output that cannot be written (checked before
/// simulating), and what Simulation throws.
RunOutcome RunScenario(const Scenario& scenario, const mjModel* model, const Chain& chain, const Backbone& curve,
                       const SchemeResult& result, Scheme* scheme, const RunOptions& opt);

/// The same for a moving scenario (curve.motion): `first` is the cold solve of motion.At(0);
/// ControlLoop runs the ticks. Writes log.csv (one row per tick), summary.json (every column's
/// median and worst, the tracking lag), timing.json (the first solve's times, the overruns and
/// the solve_seconds and overrun columns' median and worst) and, when rendering, frames,
/// still_1..4.png (at 0, 1/3, 2/3 and the end of the run), final.png, errors.png and video.mp4.
RunOutcome RunMovingScenario(const Scenario& scenario, const mjModel* model, const Chain& chain, const Motion& motion,
                             const SchemeResult& first, Scheme* scheme, const RunOptions& opt);

}  // namespace hyperfit
