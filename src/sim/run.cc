#include "hyperfit/sim/run.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <stdexcept>
#include <system_error>
#include <utility>

#include "hyperfit/model/pose.h"

#ifdef HYPERFIT_SIM_HAVE_RENDER
#include "hyperfit/render/image.h"
#include "hyperfit/render/renderer.h"
#include "hyperfit/render/video.h"
#endif
#include "hyperfit/sim/control_loop.h"
#include "hyperfit/sim/plot_script.h"
#include "still.h"

namespace hyperfit {

namespace fs = std::filesystem;

namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

std::string Join(const std::string& dir, const std::string& name) { return (fs::path(dir) / name).string(); }

// The staging folder: removed with everything in it unless committed.
class Staging {
 public:
  explicit Staging(const std::string& out_dir)
      : out_(out_dir), dir_(Join(out_dir, ".hyperfit-run-" + std::to_string(::getpid()) + ".tmp")) {
    std::error_code ec;
    fs::remove_all(dir_, ec);
    if (!fs::create_directory(dir_, ec) || ec)
      throw std::runtime_error(out_dir + ": cannot write: " + (ec ? ec.message() : std::string("cannot create ") + dir_));
    // a probe: some file systems allow mkdir but not files (or are full)
    WriteFileAtomic(Join(dir_, "probe"), "");
    fs::remove(Join(dir_, "probe"), ec);
  }
  ~Staging() {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  Staging(const Staging&) = delete;
  Staging& operator=(const Staging&) = delete;

  const std::string& dir() const { return dir_; }
  std::string path(const std::string& name) const { return Join(dir_, name); }

  // Replaces out/<name> for each name by the staged one (or removes a stale out/<name> that
  // this run did not make); `names` in order, the last one marks a complete run.
  void Commit(const std::vector<std::string>& names) {
    for (const std::string& name : names) {
      const std::string to = Join(out_, name), from = path(name);
      std::error_code ec;
      if (fs::exists(to, ec)) {
        // move the old entry aside first so that a failure leaves either old or new
        const std::string old = to + ".old-" + std::to_string(::getpid());
        fs::remove_all(old, ec);
        fs::rename(to, old, ec);
        if (ec) throw std::runtime_error(to + ": cannot replace: " + ec.message());
        fs::remove_all(old, ec);
      }
      if (fs::exists(from, ec)) {
        fs::rename(from, to, ec);
        if (ec) throw std::runtime_error(to + ": cannot write: " + ec.message());
      }
    }
  }

 private:
  std::string out_, dir_;
};

Json Number(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

// summary.json's opening keys: the scenario and how the run ended
Json SummaryHead(const Scenario& s, const SimLog& log) {
  Json j;
  j["scenario"] = s.name;
  j["description"] = s.description;
  j["model"] = s.model;
  j["status"] = log.diverged ? "diverged" : "ok";
  if (log.diverged) j["divergence"] = log.divergence;
  return j;
}

// timing.json's opening keys (its other keys mirror the summary's paths)
Json TimingHead(const Scenario& s) {
  Json j;
  j["scenario"] = s.name;
  j["note"] = "wall and CPU times of this run: they change from run to run (summary.json does not)";
  return j;
}

// the log columns that go to timing.json: measured against the wall clock (ControlLoop::Columns),
// or about how the work was carried (the mpi_ columns of a --mpi run), so that the summary of a
// --mpi run is the threaded run's
bool IsWallTimeColumn(const std::string& name) {
  return name == "solve_seconds" || name == "overrun" || name == "plan_seconds" || name.rfind("mpi_", 0) == 0;
}

// MuJoCo's warnings over the run
Json Warnings(const SimLog& log) {
  Json w;
  w["reported"] = MujocoWarningCount();
  for (int k = 0; k < mjNWARNING; ++k) w[WarningName(k)] = log.warnings[k];
  if (MujocoWarningCount() > 0) w["last"] = LastMujocoWarning();
  return w;
}

// the summary's list of the run's files (null for those not written; a moving run's stills)
// and the run's note
Json OutputsOf(const RunOutcome& out, const Staging& staging, const Json& stills) {
  Json o = {{"log", "log.csv"}, {"frames", out.frames}};
  if (!stills.is_null()) o["stills"] = stills;
  o.update({{"final", out.rendered ? Json("final.png") : Json(nullptr)},
            {"errors_plot", out.rendered ? Json("errors.png") : Json(nullptr)},
            {"video", fs::exists(staging.path("video.mp4")) ? Json("video.mp4") : Json(nullptr)}});
  if (!out.note.empty()) o["note"] = out.note;
  return o;
}

// Renders errors.png from the staged log.csv and summary.json (scripts/plot_log.py); a note
// instead when it cannot (no Python 3 or matplotlib): the run's other outputs stand.
std::string WriteErrorsPlot(const Staging& staging) {
  try {
    PlotRunErrors(staging.path("log.csv"), staging.path("summary.json"), "", staging.path("errors.png"));
  } catch (const std::exception& e) {
    std::error_code ec;
    fs::remove(staging.path("errors.png"), ec);
    return std::string("no errors.png: ") + e.what();
  }
  return "";
}

// The run's files in the staging folder: log.csv, timing.json, summary.json (out->summary,
// out->timing) and, for a rendered run, errors.png drawn from the staged log and summary (when
// it cannot be drawn, the summary says so).
void WriteRunFiles(const Staging& staging, const SimLog& log, RunOutcome* out) {
  WriteFileAtomic(staging.path("log.csv"), log.ToCsv());
  WriteFileAtomic(staging.path("timing.json"), out->timing.dump(2) + "\n");
  WriteFileAtomic(staging.path("summary.json"), out->summary.dump(2) + "\n");
#ifdef HYPERFIT_SIM_HAVE_RENDER
  if (!out->rendered) return;
  const std::string why = WriteErrorsPlot(staging);
  if (why.empty()) return;
  out->note = out->note.empty() ? why : out->note + "; " + why;
  out->summary["outputs"]["errors_plot"] = nullptr;
  out->summary["outputs"]["note"] = out->note;
  WriteFileAtomic(staging.path("summary.json"), out->summary.dump(2) + "\n");
#endif
}

#ifdef HYPERFIT_SIM_HAVE_RENDER

// The desired curve as about 300 small red spheres, its end included.
std::vector<Marker> CurveMarkers(const Backbone& c, double L) {
  std::vector<Marker> out;
  const int stride = std::max(1, c.size() / 300);
  for (int i = 0; i < c.size(); i += stride) out.push_back(Sphere(c.point(i), 0.05 * L, {0.85f, 0.1f, 0.1f, 1}));
  out.push_back(Sphere(c.point(c.size() - 1), 0.05 * L, {0.85f, 0.1f, 0.1f, 1}));
  return out;
}

// A desired segment end or junction: a large translucent green sphere.
Marker SegmentEndMarker(const Eigen::Vector3d& p, double L) { return Sphere(p, 0.3 * L, {0.1f, 0.75f, 0.2f, 0.45f}); }

// The active tip target: a cyan sphere.
Marker TipTargetMarker(const Eigen::Vector3d& p, double L) { return Sphere(p, 0.25 * L, {0.1f, 0.8f, 0.9f, 0.8f}); }

CameraSpec CameraOf(const RenderSpec& r) {
  CameraSpec cam;
  cam.name = r.camera;
  cam.lookat = r.lookat;
  cam.distance = r.distance;
  cam.azimuth = r.azimuth;
  cam.elevation = r.elevation;
  return cam;
}

// Markers that follow the robot: yaw joints as orange boxes, pitch joints as purple discs
// about the joint axis (other axes: grey discs), module ends as magenta spheres, the tip
// target (null: none).
std::vector<Marker> RobotMarkers(const Chain& ch, const RobotState& robot, const Eigen::Vector3d* tip_target,
                                 double L) {
  std::vector<Marker> out;
  const mjData* d = robot.data();
  for (int i = 0; i < ch.joints(); ++i) {
    const Eigen::Vector3d& u = ch.axis(i);  // in the joint's parent frame: z = yaw, y = pitch
    const int b = ch.body(i);
    const Eigen::Vector3d bx(d->xmat[9 * b + 0], d->xmat[9 * b + 3], d->xmat[9 * b + 6]);
    Marker mk;
    mk.pos = robot.JointAnchor(i);
    mk.R = FrameWithZ(robot.JointAxis(i), bx);
    if (std::abs(u.z()) >= std::abs(u.y()) && std::abs(u.z()) >= std::abs(u.x())) {
      mk.type = mjGEOM_BOX;
      mk.size = Eigen::Vector3d(0.13 * L, 0.13 * L, 0.13 * L);
      mk.rgba = {1.0f, 0.55f, 0.0f, 1};
    } else {
      mk.type = mjGEOM_CYLINDER;
      mk.size = Eigen::Vector3d(0.15 * L, 0.15 * L, 0.1 * L);
      mk.rgba = std::abs(u.y()) >= std::abs(u.x()) ? std::array<float, 4>{0.55f, 0.2f, 0.85f, 1}
                                                   : std::array<float, 4>{0.5f, 0.5f, 0.5f, 1};
    }
    out.push_back(mk);
  }
  for (int j = 1; j <= robot.modules(); ++j) out.push_back(Sphere(robot.JunctionPosition(j), 0.2 * L, {0.9f, 0.1f, 0.8f, 1}));
  if (tip_target) out.push_back(TipTargetMarker(*tip_target, L));
  return out;
}

// A static run's markers that do not move: the desired curve (about 300 small spheres), the
// desired segment end frames, every tip target (small and translucent; the active one is
// drawn with the robot).
std::vector<Marker> StaticMarkers(const Simulation& sim, const std::vector<TipTarget>& tips, double L) {
  std::vector<Marker> out = CurveMarkers(sim.curve(), L);
  const Segmentation& seg = sim.result().segmentation;
  for (size_t j = 0; j < seg.frames.size(); ++j) {
    const bool has_end = j == 0 || (j - 1 < seg.end_index.size() && seg.end_index[j - 1] >= 0);
    if (!has_end) continue;
    out.push_back(SegmentEndMarker(seg.frames[j].p, L));
  }
  for (const TipTarget& t : tips) out.push_back(Sphere(t.pos, 0.15 * L, {0.1f, 0.8f, 0.9f, 0.5f}));
  return out;
}

// A moving run's markers of the current tick: its curve in red, its junctions in green, its
// tip target.
std::vector<Marker> TickMarkers(const ControlLoop& loop, double L) {
  std::vector<Marker> out = CurveMarkers(loop.curve(), L);
  for (const EndFrame& e : loop.result().junctions) out.push_back(SegmentEndMarker(e.frame.p, L));
  if (const Eigen::Vector3d* tip = loop.tip_target()) out.push_back(TipTargetMarker(*tip, L));
  return out;
}

// video.mp4 from the staged frames; a note when there is none
std::string EncodeVideo(const Staging& staging, double fps) {
  if (!FfmpegAvailable()) return "ffmpeg is not on PATH: no video";
  try {
    EncodeMp4(Join(staging.path("frames"), "frame_%05d.png"), fps, staging.path("video.mp4"));
  } catch (const std::exception& e) {
    return std::string("no video: ") + e.what();
  }
  return "";
}

#endif  // HYPERFIT_SIM_HAVE_RENDER

// What every run shares: the staging folder in out_dir, the rendering (frames, stills,
// final.png and the video, timed), and the tail that writes summary.json, timing.json and
// log.csv and moves them all into place.
class RunFiles {
 public:
  // Checks and prepares out_dir: throws if it cannot be written, before any work.
  RunFiles(const Scenario& s, const RunOptions& opt, const char* who) : s_(s), opt_(opt), staging_(Prepare(opt, who)) {
    out_.out_dir = opt.out_dir;
    render_ = opt.render && RenderAvailable();
    if (opt.render && !render_) out_.note = "rendering is not part of this build";
  }

  RunOutcome& out() { return out_; }
  bool rendering() const { return render_; }
  // the simulated time between frames (0: no frames)
  double frame_dt() const { return render_ ? 1.0 / s_.render.fps : 0.0; }
  double render_seconds() const { return render_seconds_; }

#ifdef HYPERFIT_SIM_HAVE_RENDER
  // Starts rendering a run of model m: the frames' renderer and the frames folder.
  void StartRendering(const mjModel* m) {
    const Clock::time_point a = Clock::now();
    model_ = m;
    frames_ = std::make_unique<OffscreenRenderer>(m, s_.render.width, s_.render.height, kMaxGeoms);
    fs::create_directory(staging_.path("frames"));
    render_seconds_ += Seconds(a, Clock::now());
  }

  // frames/frame_%05d.png: state d with the markers, the scenario's name and t in a corner
  void WriteFrame(const mjData* d, const std::vector<Marker>& markers, double t) {
    const Clock::time_point a = Clock::now();
    char text[128];
    std::snprintf(text, sizeof text, "%s  t = %.2f s", s_.name.c_str(), t);
    const Image img = frames_->Render(d, CameraOf(s_.render), markers, text);
    char name[64];
    std::snprintf(name, sizeof name, "frame_%05d.png", out_.frames);
    WritePng(Join(staging_.path("frames"), name), img);
    ++out_.frames;
    render_seconds_ += Seconds(a, Clock::now());
  }

  // The still `name` of the robot showing c at time t.
  void WriteStill(const std::string& name, const Chain& chain, const RobotState& robot, const StillContent& c,
                  double t) {
    const Clock::time_point a = Clock::now();
    if (!stills_) {
      const auto [w, h] = StillSize(model_);
      stills_ = std::make_unique<OffscreenRenderer>(model_, w, h, kMaxGeoms);
    }
    WritePng(staging_.path(name), RenderStill(*stills_, chain, robot, c, t));
    render_seconds_ += Seconds(a, Clock::now());
  }
#endif

  // The tail's rendering: final.png (the robot showing c at time t) and the video.
  void RenderFinal(const Chain& chain, const RobotState& robot, const StillContent& c, double t) {
    out_.diverged = out_.log.diverged;
    std::string video_note;
#ifdef HYPERFIT_SIM_HAVE_RENDER
    if (render_) {
      WriteStill("final.png", chain, robot, c, t);
      const Clock::time_point a = Clock::now();
      if (s_.render.video && out_.frames > 0) video_note = EncodeVideo(staging_, s_.render.fps);
      render_seconds_ += Seconds(a, Clock::now());
      out_.rendered = true;
      // done drawing: the renderers go before the model they draw
      frames_.reset();
      stills_.reset();
    }
#else
    (void)chain, (void)robot, (void)c, (void)t;
#endif
    if (!video_note.empty()) out_.note = video_note;
  }

  // The tail's files: summary.json (`summary`, then the warnings, the outputs and what
  // opt.extend adds), timing.json and log.csv; then every file of the run moved into place
  // (`still_files`: a moving run's stills, listed in the outputs as `stills`).
  RunOutcome Commit(Json summary, Json timing, const Json& stills = nullptr,
                    const std::vector<std::string>& still_files = {}) {
    summary["warnings"] = Warnings(out_.log);
    summary["outputs"] = OutputsOf(out_, staging_, stills);
    if (opt_.extend) opt_.extend(out_.log, &summary, &timing);
    out_.summary = std::move(summary);
    out_.timing = std::move(timing);
    WriteRunFiles(staging_, out_.log, &out_);
    std::vector<std::string> names{"log.csv", "frames", "final.png", "errors.png", "video.mp4"};
    names.insert(names.end(), still_files.begin(), still_files.end());
    names.push_back("timing.json");
    names.push_back("summary.json");
    staging_.Commit(names);
    return std::move(out_);
  }

 private:
  static constexpr int kMaxGeoms = 4000;  // the robot's geoms and every marker of a scene

  static std::string Prepare(const RunOptions& opt, const char* who) {
    if (opt.out_dir.empty()) throw std::invalid_argument(std::string(who) + ": no output folder");
    InstallMujocoHandlers();
    ResetMujocoWarnings();
    MakeDirs(opt.out_dir);
    return opt.out_dir;
  }

  const Scenario& s_;
  const RunOptions& opt_;
  Staging staging_;
  RunOutcome out_;
  bool render_ = false;
  double render_seconds_ = 0;
#ifdef HYPERFIT_SIM_HAVE_RENDER
  const mjModel* model_ = nullptr;
  std::unique_ptr<OffscreenRenderer> frames_, stills_;  // the stills' made at the first still
#endif
};

// ---- a static run ----

// the errors' final and peak values (the columns before the joints'; those are in the log only)
void AddFinalAndPeak(const SimLog& log, Json* j) {
  Json fin = Json::object(), peak = Json::object();
  const int errors_end = log.Column("failed_modules") + 1;
  for (int c = 1; c < errors_end; ++c) {
    double mx = -INFINITY;
    for (const std::vector<double>& r : log.rows) mx = std::max(mx, r[c]);
    fin[log.columns[c]] = log.rows.empty() ? Json(nullptr) : Number(log.rows.back()[c]);
    peak[log.columns[c]] = log.rows.empty() ? Json(nullptr) : Number(mx);
  }
  (*j)["final"] = fin;
  (*j)["peak"] = peak;
}

constexpr int kTipErrorColumn = 1;  // Simulation::Columns' tip_error

// settled: the tip stays within settle_tol of the kinematic solution from then on (null: never)
Json SettlingTime(const SimLog& log, double settle_tol) {
  if (log.diverged || log.rows.empty()) return nullptr;
  int first = -1;
  for (int r = static_cast<int>(log.rows.size()) - 1; r >= 0 && log.rows[r][kTipErrorColumn] <= settle_tol; --r)
    first = r;
  return first >= 0 ? Json(log.rows[first][0]) : Json(nullptr);
}

Json TipMoves(const std::vector<TipMoveRecord>& moves) {
  Json tm = Json::array();
  for (const TipMoveRecord& t : moves)
    tm.push_back({{"start", t.time},
                  {"target", {t.target.x(), t.target.y(), t.target.z()}},
                  {"move_time", t.move_time},
                  {"status", t.status},
                  {"kinematic_tip_error", t.kinematic_tip_error},
                  {"config_change", t.config_change},
                  {"kinematic_body_motion", t.kinematic_body_motion},
                  {"end", t.end_time},
                  {"tip_error", t.tip_error},
                  {"tip_goal_error", t.tip_goal_error},
                  {"body_motion", t.body_motion}});
  return tm;
}

// faults and modules that did not meet their constraints: the run went on, and says so
void AddFaults(const SimLog& log, const SchemeResult& result, Json* j) {
  Json f = Json::array();
  for (const FaultRecord& r : log.faults)
    f.push_back({{"time", r.time}, {"kind", r.kind}, {"module", r.module}, {"status", r.status}, {"message", r.message}});
  (*j)["faults"] = f;
  (*j)["failed_modules"] = log.failed_modules;
  Json unconverged = Json::array();
  for (size_t m = 0; m < result.modules.size(); ++m) {
    const ModuleReport& mr = result.modules[m];
    if (mr.kind == ModuleKind::kFull && mr.solution.status != SolveStatus::kConverged)
      unconverged.push_back({{"module", static_cast<int>(m) + 1}, {"status", ToString(mr.solution.status)}});
  }
  (*j)["unconverged_modules"] = unconverged;
}

// A static run's summary.json up to the warnings.
Json StaticSummary(const Scenario& s, const Simulation& sim, const SchemeResult& result, const SimLog& log) {
  Json j = SummaryHead(s, log);
  j["solver"] = SolveReport(result, sim.chain(), false);
  j["sim"] = {{"duration", s.sim.duration},
              {"move_time", s.sim.move_time},
              {"timestep", sim.model()->opt.timestep},
              {"gravity", s.sim.gravity},
              {"gravity_compensation", s.sim.gravity_compensation},
              {"log_every", s.sim.log_every},
              {"settle_tol", s.sim.settle_tol},
              {"steps", log.steps},
              {"simulated_time", log.sim_time},
              {"log_rows", static_cast<long>(log.rows.size())}};
  AddFinalAndPeak(log, &j);
  j["settling_time"] = SettlingTime(log, s.sim.settle_tol);
  if (!log.tip_moves.empty()) j["tip_moves"] = TipMoves(log.tip_moves);
  AddFaults(log, result, &j);
  return j;
}

// A static run's timing.json: the solve's and the run's wall and CPU times.
Json StaticTiming(const Scenario& s, const SchemeResult& result, const SimLog& log, double solve_seconds,
                  double render_seconds) {
  Json timing = TimingHead(s);
  timing["solver"] = SolveTimings(result);
  timing["timings"] = {{"solve_seconds", solve_seconds},
                       {"simulate_seconds", log.step_seconds},
                       {"render_seconds", render_seconds},
                       {"steps_per_second", log.step_seconds > 0 ? log.steps / log.step_seconds : 0.0}};
  return timing;
}

// The still of a static run: the desired curve, the solved segment ends, every tip target.
StillContent StaticStill(const Simulation& sim, const Scenario& s) {
  StillContent c;
  c.curve = &sim.curve();
  c.title = s.name;
  const Segmentation& seg = sim.result().segmentation;
  for (size_t j = 0; j < seg.frames.size(); ++j)
    if (j == 0 || (j - 1 < seg.end_index.size() && seg.end_index[j - 1] >= 0)) c.segment_ends.push_back(seg.frames[j].p);
  for (int j = 1; j <= sim.modules(); ++j) c.module_ends.push_back(sim.JunctionPosition(j));
  for (const TipTarget& tt : s.sim.tip_targets) c.tip_targets.push_back(tt.pos);
  return c;
}

// Progress on stderr, at most ten times a second (an empty callback without opt.progress).
Simulation::RowCallback ProgressLine(const Scenario& s, bool progress) {
  if (!progress) return {};
  auto last = std::make_shared<Clock::time_point>(Clock::now());
  return [&s, last](const Simulation&, const std::vector<double>& row) {
    const Clock::time_point now = Clock::now();
    if (Seconds(*last, now) < 0.1) return;
    *last = now;
    std::fprintf(stderr, "\r%s: t = %.3f / %.3f s  tip_error %.3e   ", s.name.c_str(), row[0], s.sim.duration,
                 row[kTipErrorColumn]);
    std::fflush(stderr);
  };
}

// ---- a moving run ----

// The median and the worst of one log column over the run (forces: of their magnitudes).
Json MedianAndWorst(const SimLog& log, int c, bool magnitude) {
  std::vector<double> v;
  for (const std::vector<double>& r : log.rows)
    if (std::isfinite(r[c])) v.push_back(magnitude ? std::abs(r[c]) : r[c]);
  if (v.empty()) return {{"median", nullptr}, {"worst", nullptr}};
  std::sort(v.begin(), v.end());
  const size_t h = v.size() / 2;
  const double median = v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
  return {{"median", median}, {"worst", v.back()}};
}

// The tracking lag: the delay (a whole number of ticks, up to kMaxLagSeconds) by which the
// simulated joints best match the targets, RMS over joints and ticks.
constexpr double kMaxLagSeconds = 0.5;  // a servo lagging more than this is not tracking
Json TrackingLag(const SimLog& log, int joints, const std::string& first_joint) {
  const int target0 = log.Column("target_" + first_joint), qpos0 = log.Column("qpos_" + first_joint);
  if (target0 < 0 || qpos0 < 0 || log.rows.size() < 2) return nullptr;
  const double tick = log.rows[1][0] - log.rows[0][0];
  const int max_lag = std::min(static_cast<int>(log.rows.size()) / 2, static_cast<int>(kMaxLagSeconds / tick));
  double best = INFINITY;
  int best_lag = 0;
  for (int lag = 0; lag <= max_lag; ++lag) {
    double sum = 0;
    long count = 0;
    for (size_t r = lag; r < log.rows.size(); ++r)
      for (int i = 0; i < joints; ++i) {
        const double e = log.rows[r][qpos0 + i] - log.rows[r - lag][target0 + i];
        sum += e * e;
        ++count;
      }
    const double rms = std::sqrt(sum / std::max(1L, count));
    if (rms < best) {
      best = rms;
      best_lag = lag;
    }
  }
  return {{"seconds", best_lag * tick}, {"joint_rms_at_lag", best}};
}

// The joint targets' chatter: their total travel over the ticks divided by the travel of their
// moving average over kChatterWindow seconds (1: the targets move as smoothly as their trend).
constexpr double kChatterWindow = 0.1;

double Chatter(const SimLog& log, int joints, const std::string& first_joint, double rate_hz) {
  const int target0 = log.Column("target_" + first_joint);
  const int window = std::max(1, static_cast<int>(std::lround(kChatterWindow * rate_hz)));
  const size_t rows = log.rows.size();
  double travel = 0, smooth = 0;
  for (int i = 0; i < joints; ++i) {
    double sum = 0, mean_before = 0;
    for (size_t r = 0; r < rows; ++r) {
      // the trailing average over the last `window` ticks (fewer at the start)
      sum += log.rows[r][target0 + i];
      if (r >= static_cast<size_t>(window)) sum -= log.rows[r - window][target0 + i];
      const double mean = sum / static_cast<double>(std::min<size_t>(r + 1, window));
      if (r > 0) {
        travel += std::abs(log.rows[r][target0 + i] - log.rows[r - 1][target0 + i]);
        smooth += std::abs(mean - mean_before);
      }
      mean_before = mean;
    }
  }
  return smooth > 0 ? travel / smooth : 1.0;
}

// the largest value of column `name` over the ticks
double ColumnMax(const SimLog& log, const std::string& name) {
  const int c = log.Column(name);
  double m = 0;
  for (const std::vector<double>& r : log.rows) m = std::max(m, r[c]);
  return m;
}

// every column's median and worst over the ticks (forces: magnitudes), the ones measured
// against the wall clock apart; the targets and positions are in the log only
void SplitTicks(const SimLog& log, Json* ticks, Json* wall_ticks) {
  *ticks = Json::object();
  *wall_ticks = Json::object();
  for (size_t c = 1; c < log.columns.size(); ++c) {
    const std::string& name = log.columns[c];
    if (name.rfind("target_", 0) == 0 || name.rfind("qpos_", 0) == 0) continue;
    (IsWallTimeColumn(name) ? *wall_ticks : *ticks)[name] =
        MedianAndWorst(log, static_cast<int>(c), name.rfind("force_", 0) == 0);
  }
}

// A moving run's summary.json up to the warnings.
Json MovingSummary(const Scenario& s, const ControlLoop& loop, const SchemeResult& first, const SimLog& log,
                   const Json& ticks) {
  Json j = SummaryHead(s, log);
  j["motion"] = s.motion.type;
  if (s.base.roll_chosen) j["base_roll_deg"] = s.base.roll / kDeg;
  j["first_solve"] = SolveReport(first, loop.chain(), false);
  long met = 0;
  const int met_col = log.Column("all_met");
  for (const std::vector<double>& r : log.rows) met += r[met_col] == 1;
  const Controller& c = loop.controller();
  const int joints = loop.chain().joints();
  j["control"] = {{"rate_hz", s.control.rate_hz},
                  {"ticks", static_cast<long>(log.rows.size())},
                  {"all_met_ticks", met},
                  {"rechosen", loop.rechosen()},
                  {"plans", c.plans()},
                  {"plans_asked", c.asked()},
                  {"replan_ticks", c.params().replan_ticks},
                  {"cold_on_tick", loop.cold_on_tick()},
                  {"chatter", Chatter(log, joints, loop.chain().joint_name(0), s.control.rate_hz)},
                  {"target_speed_max", ColumnMax(log, "target_speed_max")},
                  {"joint_speed_limit", c.params().speed_limit},
                  {"period_seconds", 1 / s.control.rate_hz}};
  j["sim"] = {{"duration", s.sim.duration},
              {"timestep", loop.model()->opt.timestep},
              {"gravity", s.sim.gravity},
              {"gravity_compensation", s.sim.gravity_compensation},
              {"steps", log.steps},
              {"simulated_time", log.sim_time}};
  j["ticks"] = ticks;
  j["tracking_lag"] = TrackingLag(log, loop.chain().joints(), loop.chain().joint_name(0));
  return j;
}

// A moving run's timing.json: the first solve's times, the overruns, the wall-clock columns.
Json MovingTiming(const Scenario& s, const ControlLoop& loop, const SchemeResult& first, const SimLog& log,
                  const Json& wall_ticks, double first_solve_seconds, double render_seconds) {
  Json timing = TimingHead(s);
  timing["first_solve"] = SolveTimings(first);
  timing["control"] = {{"overruns", loop.overruns()}, {"period_seconds", 1 / s.control.rate_hz}};
  timing["ticks"] = wall_ticks;
  timing["timings"] = {{"first_solve_seconds", first_solve_seconds},
                       {"simulate_seconds", log.step_seconds},
                       {"render_seconds", render_seconds}};
  return timing;
}

// The still of a moving run's tick: its curve, junctions and tip target.
StillContent TickStill(const ControlLoop& loop, const Scenario& s) {
  StillContent c;
  c.curve = &loop.curve();
  c.title = s.name;
  for (const EndFrame& e : loop.result().junctions) c.segment_ends.push_back(e.frame.p);
  for (int j = 1; j <= loop.modules(); ++j) c.module_ends.push_back(loop.JunctionPosition(j));
  if (const Eigen::Vector3d* tip = loop.tip_target()) c.tip_targets.push_back(*tip);
  return c;
}

// A moving run's stills beside its video: still_<k>.png at these fractions of the run.
constexpr double kStillAt[] = {0.0, 1.0 / 3, 2.0 / 3, 1.0};
constexpr size_t kStills = sizeof kStillAt / sizeof kStillAt[0];

std::string StillName(size_t k) { return "still_" + std::to_string(k) + ".png"; }

}  // namespace

bool RenderAvailable() {
#ifdef HYPERFIT_SIM_HAVE_RENDER
  return true;
#else
  return false;
#endif
}

RunOutcome RunScenario(const Scenario& s, const mjModel* model, const Chain& chain, const Backbone& curve,
                       const SchemeResult& result, Scheme* scheme, const RunOptions& opt) {
  RunFiles files(s, opt, "RunScenario");  // throws if out_dir is not writable, before any work
  Simulation sim(model, chain, curve, result, s.sim, s.scheme.module_joints, scheme);
  Simulation::FrameCallback on_frame;
#ifdef HYPERFIT_SIM_HAVE_RENDER
  const double L = chain.length() / std::max(1, chain.joints());
  std::vector<Marker> fixed;
  if (files.rendering()) {
    files.StartRendering(sim.model());
    fixed = StaticMarkers(sim, s.sim.tip_targets, L);
    on_frame = [&](const Simulation& sm, double t) {
      std::vector<Marker> mk = fixed;
      const std::vector<Marker> robot = RobotMarkers(sm.chain(), sm.state(), sm.tip_target(), L);
      mk.insert(mk.end(), robot.begin(), robot.end());
      files.WriteFrame(sm.data(), mk, t);
    };
  }
#endif
  RunOutcome& out = files.out();
  out.log = sim.Run(on_frame, files.frame_dt(), ProgressLine(s, opt.progress));
  const SimLog& log = out.log;
  if (opt.progress) {
    std::fprintf(stderr, "\r%s: t = %.3f / %.3f s  %s%40s\n", s.name.c_str(), log.sim_time, s.sim.duration,
                 log.diverged ? "diverged" : "done", "");
  }
  files.RenderFinal(chain, sim.state(), StaticStill(sim, s), log.sim_time);
  const double solve_seconds = opt.solve_seconds >= 0 ? opt.solve_seconds : result.seconds;
  return files.Commit(StaticSummary(s, sim, result, log),
                      StaticTiming(s, result, log, solve_seconds, files.render_seconds()));
}

RunOutcome RunMovingScenario(const Scenario& s, const mjModel* model, const Chain& chain, const Motion& motion,
                             const SchemeResult& first, Scheme* scheme, const RunOptions& opt) {
  RunFiles files(s, opt, "RunMovingScenario");
  ControlLoop loop(model, chain, motion, first, scheme, s.sim, s.control, s.scheme.module_joints);
  if (opt.extra_row) loop.AddColumns(opt.extra_columns, opt.extra_row);
  ControlLoop::FrameCallback on_frame;
  Json stills = Json::array();  // a few frames kept beside the video
#ifdef HYPERFIT_SIM_HAVE_RENDER
  const double L = chain.length() / std::max(1, chain.joints());
  size_t next_still = 0;
  if (files.rendering()) {
    files.StartRendering(loop.model());
    on_frame = [&](const ControlLoop& lp, double t) {
      std::vector<Marker> mk = TickMarkers(lp, L);
      const std::vector<Marker> robot = RobotMarkers(lp.chain(), lp.state(), lp.tip_target(), L);
      mk.insert(mk.end(), robot.begin(), robot.end());
      files.WriteFrame(lp.data(), mk, t);
      while (next_still < kStills && t + 0.5 / s.render.fps >= kStillAt[next_still] * s.sim.duration) {
        const std::string name = StillName(++next_still);
        files.WriteStill(name, lp.chain(), lp.state(), TickStill(lp, s), t);
        stills.push_back({{"file", name}, {"time", t}});
      }
    };
  }
#endif
  RunOutcome& out = files.out();
  out.log = loop.Run(on_frame, files.frame_dt());
  const SimLog& log = out.log;
  files.RenderFinal(chain, loop.state(), TickStill(loop, s), log.rows.empty() ? 0.0 : log.rows.back()[0]);
  Json ticks, wall_ticks;
  SplitTicks(log, &ticks, &wall_ticks);
  const double first_solve_seconds = opt.solve_seconds >= 0 ? opt.solve_seconds : first.seconds;
  std::vector<std::string> still_files;
  for (size_t k = 1; k <= kStills; ++k) still_files.push_back(StillName(k));
  return files.Commit(MovingSummary(s, loop, first, log, ticks),
                      MovingTiming(s, loop, first, log, wall_ticks, first_solve_seconds, files.render_seconds()),
                      stills, still_files);
}

}  // namespace hyperfit
