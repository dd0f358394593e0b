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

#ifdef HYPERFIT_SIM_HAVE_RENDER
#include "hyperfit/render/image.h"
#include "hyperfit/render/plot.h"
#include "hyperfit/render/renderer.h"
#include "hyperfit/render/video.h"
#endif
#include "hyperfit/sim/control_loop.h"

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

// MuJoCo's warnings over the run
Json Warnings(const SimLog& log) {
  Json w;
  w["reported"] = MujocoWarningCount();
  for (int k = 0; k < mjNWARNING; ++k) w[WarningName(k)] = log.warnings[k];
  if (MujocoWarningCount() > 0) w["last"] = LastMujocoWarning();
  return w;
}

#ifdef HYPERFIT_SIM_HAVE_RENDER

Eigen::Matrix3d FrameWithZ(const Eigen::Vector3d& z_in, const Eigen::Vector3d& x_hint) {
  const Eigen::Vector3d z = z_in.normalized();
  Eigen::Vector3d x = x_hint - x_hint.dot(z) * z;
  if (x.norm() < 1e-6) x = z.unitOrthogonal();
  x.normalize();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  return R;
}

Marker Sphere(const Eigen::Vector3d& p, double r, std::array<float, 4> rgba) {
  Marker mk;
  mk.type = mjGEOM_SPHERE;
  mk.pos = p;
  mk.size = Eigen::Vector3d::Constant(r);
  mk.rgba = rgba;
  return mk;
}

// The desired curve as about 300 small red spheres, its end included.
std::vector<Marker> CurveMarkers(const Backbone& c, double L) {
  std::vector<Marker> out;
  const int stride = std::max(1, c.size() / 300);
  for (int i = 0; i < c.size(); i += stride) out.push_back(Sphere(c.point(i), 0.05 * L, {0.85f, 0.1f, 0.1f, 1}));
  out.push_back(Sphere(c.point(c.size() - 1), 0.05 * L, {0.85f, 0.1f, 0.1f, 1}));
  return out;
}

CameraSpec CameraOf(const RenderSpec& r) {
  CameraSpec cam;
  cam.name = r.camera;
  cam.lookat = r.lookat;
  cam.distance = r.distance;
  cam.azimuth = r.azimuth;
  cam.elevation = r.elevation;
  return cam;
}

// Markers that do not move: the desired curve (about 300 small spheres) and the desired
// segment end frames (large translucent green spheres), the tip targets.
std::vector<Marker> StaticMarkers(const Simulation& sim, const std::vector<TipTarget>& tips, double L) {
  std::vector<Marker> out = CurveMarkers(sim.curve(), L);
  const Segmentation& seg = sim.result().segmentation;
  for (size_t j = 0; j < seg.frames.size(); ++j) {
    const bool has_end = j == 0 || (j - 1 < seg.end_index.size() && seg.end_index[j - 1] >= 0);
    if (!has_end) continue;
    out.push_back(Sphere(seg.frames[j].p, 0.3 * L, {0.1f, 0.75f, 0.2f, 0.45f}));
  }
  // every tip target, small and translucent (the active one is drawn by MovingMarkers)
  for (const TipTarget& t : tips) out.push_back(Sphere(t.pos, 0.15 * L, {0.1f, 0.8f, 0.9f, 0.5f}));
  return out;
}

// Markers that follow the robot: yaw joints as orange boxes, pitch joints as purple discs
// about the joint axis (other axes: grey discs), module ends as magenta spheres, the tip target.
template <class Sim>
std::vector<Marker> MovingMarkers(const Sim& sim, double L) {
  std::vector<Marker> out;
  const Chain& ch = sim.chain();
  const mjData* d = sim.data();
  for (int i = 0; i < ch.joints(); ++i) {
    const Eigen::Vector3d& u = ch.axis(i);  // in the joint's parent frame: z = yaw, y = pitch
    const Eigen::Vector3d a = sim.JointAxis(i);
    const int b = ch.body(i);
    const Eigen::Vector3d bx(d->xmat[9 * b + 0], d->xmat[9 * b + 3], d->xmat[9 * b + 6]);
    Marker mk;
    mk.pos = sim.JointAnchor(i);
    mk.R = FrameWithZ(a, bx);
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
  for (int j = 1; j <= sim.modules(); ++j) out.push_back(Sphere(sim.JunctionPosition(j), 0.2 * L, {0.9f, 0.1f, 0.8f, 1}));
  if (const Eigen::Vector3d* t = sim.tip_target()) out.push_back(Sphere(*t, 0.25 * L, {0.1f, 0.8f, 0.9f, 0.8f}));
  return out;
}

std::array<float, 3> Palette(int i) {
  static const std::array<float, 3> k[] = {{0.85f, 0.1f, 0.1f}, {0.1f, 0.35f, 0.85f}, {0.1f, 0.65f, 0.2f},
                                           {0.85f, 0.5f, 0.0f}, {0.55f, 0.2f, 0.8f}, {0.0f, 0.65f, 0.7f},
                                           {0.6f, 0.4f, 0.2f},  {0.9f, 0.3f, 0.6f}, {0.4f, 0.4f, 0.4f}};
  return k[i % 9];
}

// errors.png: the named log columns against time, log scale
void WriteErrorsPlot(const std::string& path, const std::string& title, const SimLog& log,
                     const std::vector<std::string>& cols) {
  std::vector<PlotSeries> series;
  for (size_t k = 0; k < cols.size(); ++k) {
    const int c = log.Column(cols[k]);
    if (c < 0) continue;
    PlotSeries ps;
    ps.name = cols[k];
    ps.rgb = Palette(static_cast<int>(k));
    for (const std::vector<double>& r : log.rows) {
      ps.x.push_back(r[0]);
      ps.y.push_back(r[c]);
    }
    series.push_back(std::move(ps));
  }
  PlotSpec ps;
  ps.title = title;  // short: a long title runs into the y label
  ps.xlabel = "time (s)";
  ps.ylabel = "error (model units)";
  ps.log_y = true;
  WritePng(path, RenderPlot(ps, series));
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
  if (opt.out_dir.empty()) throw std::invalid_argument("RunScenario: no output folder");
  InstallMujocoHandlers();
  ResetMujocoWarnings();
  RunOutcome out;
  out.out_dir = opt.out_dir;
  MakeDirs(opt.out_dir);
  Staging staging(opt.out_dir);  // throws if out_dir is not writable, before any work

  Simulation sim(model, chain, curve, result, s.sim, s.scheme.module_joints, scheme);
  const bool render = opt.render && RenderAvailable();
  if (opt.render && !render) out.note = "rendering is not part of this build";
  double render_seconds = 0;

  Simulation::FrameCallback on_frame;
#ifdef HYPERFIT_SIM_HAVE_RENDER
  std::unique_ptr<OffscreenRenderer> renderer;
  std::vector<Marker> static_markers;
  const double L = chain.length() / std::max(1, chain.joints());
  const CameraSpec cam = CameraOf(s.render);
  auto render_state = [&](const Simulation& sm, double t) {
    std::vector<Marker> mk = static_markers;
    const std::vector<Marker> moving = MovingMarkers(sm, L);
    mk.insert(mk.end(), moving.begin(), moving.end());
    char text[128];
    std::snprintf(text, sizeof text, "%s  t = %.2f s", s.name.c_str(), t);
    return renderer->Render(sm.data(), cam, mk, text);
  };
  if (render) {
    const Clock::time_point a = Clock::now();
    renderer = std::make_unique<OffscreenRenderer>(sim.model(), s.render.width, s.render.height, 4000);
    static_markers = StaticMarkers(sim, s.sim.tip_targets, L);
    fs::create_directory(staging.path("frames"));
    render_seconds += Seconds(a, Clock::now());
    on_frame = [&](const Simulation& sm, double t) {
      const Clock::time_point b = Clock::now();
      char name[64];
      std::snprintf(name, sizeof name, "frame_%05d.png", out.frames);
      WritePng(Join(staging.path("frames"), name), render_state(sm, t));
      ++out.frames;
      render_seconds += Seconds(b, Clock::now());
    };
  }
#endif

  // progress on stderr, at most ten times a second
  Clock::time_point last_progress = Clock::now();
  const int tip_col = 1;
  Simulation::RowCallback on_row;
  if (opt.progress) {
    on_row = [&](const Simulation&, const std::vector<double>& row) {
      const Clock::time_point now = Clock::now();
      if (Seconds(last_progress, now) < 0.1) return;
      last_progress = now;
      std::fprintf(stderr, "\r%s: t = %.3f / %.3f s  tip_error %.3e   ", s.name.c_str(), row[0], s.sim.duration,
                   row[tip_col]);
      std::fflush(stderr);
    };
  }

  out.log = sim.Run(on_frame, render ? 1.0 / s.render.fps : 0.0, on_row);
  const SimLog& log = out.log;
  out.diverged = log.diverged;
  if (opt.progress) {
    std::fprintf(stderr, "\r%s: t = %.3f / %.3f s  %s%40s\n", s.name.c_str(), log.sim_time, s.sim.duration,
                 log.diverged ? "diverged" : "done", "");
  }

  // render outputs
  std::string video_note;
#ifdef HYPERFIT_SIM_HAVE_RENDER
  if (render) {
    const Clock::time_point a = Clock::now();
    WritePng(staging.path("final.png"), render_state(sim, log.sim_time));
    std::vector<std::string> cols{"tip_error", "tip_goal_error"};
    for (int j = 1; j <= sim.modules(); ++j) cols.push_back("junction" + std::to_string(j) + "_error");
    cols.push_back("shape_rms");
    WriteErrorsPlot(staging.path("errors.png"), s.name, log, cols);
    if (s.render.video && out.frames > 0) video_note = EncodeVideo(staging, s.render.fps);
    render_seconds += Seconds(a, Clock::now());
    out.rendered = true;
  }
#endif
  if (!video_note.empty()) out.note = video_note;

  // summary
  Json j = SummaryHead(s, log);
  j["solver"] = SolveReport(result, chain);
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
  Json fin = Json::object(), peak = Json::object();
  for (size_t c = 1; c < log.columns.size(); ++c) {
    double mx = -INFINITY;
    for (const std::vector<double>& r : log.rows) mx = std::max(mx, r[c]);
    fin[log.columns[c]] = log.rows.empty() ? Json(nullptr) : Number(log.rows.back()[c]);
    peak[log.columns[c]] = log.rows.empty() ? Json(nullptr) : Number(mx);
  }
  j["final"] = fin;
  j["peak"] = peak;
  // settled: the tip stays within settle_tol of the kinematic solution from then on
  Json settle = nullptr;
  if (!log.diverged && !log.rows.empty()) {
    int first = -1;
    for (int r = static_cast<int>(log.rows.size()) - 1; r >= 0 && log.rows[r][tip_col] <= s.sim.settle_tol; --r) first = r;
    if (first >= 0) settle = log.rows[first][0];
  }
  j["settling_time"] = settle;
  if (!log.tip_moves.empty()) {
    Json tm = Json::array();
    for (const TipMoveRecord& t : log.tip_moves)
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
    j["tip_moves"] = tm;
  }
  // faults and modules that did not meet their constraints: the run went on, and says so
  {
    Json f = Json::array();
    for (const FaultRecord& r : log.faults)
      f.push_back({{"time", r.time}, {"kind", r.kind}, {"module", r.module}, {"status", r.status}, {"message", r.message}});
    j["faults"] = f;
    j["failed_modules"] = log.failed_modules;
    Json unconverged = Json::array();
    for (size_t m = 0; m < result.modules.size(); ++m) {
      const ModuleReport& mr = result.modules[m];
      if (mr.kind == ModuleKind::kFull && mr.solution.status != SolveStatus::kConverged)
        unconverged.push_back({{"module", static_cast<int>(m) + 1}, {"status", ToString(mr.solution.status)}});
    }
    j["unconverged_modules"] = unconverged;
  }
  j["warnings"] = Warnings(log);
  const double solve_seconds = opt.solve_seconds >= 0 ? opt.solve_seconds : result.seconds;
  j["timings"] = {{"solve_seconds", solve_seconds},
                  {"simulate_seconds", log.step_seconds},
                  {"render_seconds", render_seconds},
                  {"steps_per_second", log.step_seconds > 0 ? log.steps / log.step_seconds : 0.0}};
  j["outputs"] = {{"log", "log.csv"},
                  {"frames", out.frames},
                  {"final", out.rendered ? Json("final.png") : Json(nullptr)},
                  {"errors_plot", out.rendered ? Json("errors.png") : Json(nullptr)},
                  {"video", fs::exists(staging.path("video.mp4")) ? Json("video.mp4") : Json(nullptr)}};
  if (!out.note.empty()) j["outputs"]["note"] = out.note;
  out.summary = j;

  WriteFileAtomic(staging.path("log.csv"), log.ToCsv());
  WriteFileAtomic(staging.path("summary.json"), j.dump(2) + "\n");
  staging.Commit({"log.csv", "frames", "final.png", "errors.png", "video.mp4", "summary.json"});
  return out;
}

}  // namespace hyperfit

namespace hyperfit {

namespace {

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

}  // namespace

RunOutcome RunMovingScenario(const Scenario& s, const mjModel* model, const Chain& chain, const Motion& motion,
                             const SchemeResult& first, Scheme* scheme, const RunOptions& opt) {
  if (opt.out_dir.empty()) throw std::invalid_argument("RunMovingScenario: no output folder");
  InstallMujocoHandlers();
  ResetMujocoWarnings();
  RunOutcome out;
  out.out_dir = opt.out_dir;
  MakeDirs(opt.out_dir);
  Staging staging(opt.out_dir);

  ControlLoop loop(model, chain, motion, first, scheme, s.sim, s.control, s.scheme.module_joints);
  const bool render = opt.render && RenderAvailable();
  if (opt.render && !render) out.note = "rendering is not part of this build";
  double render_seconds = 0;
  ControlLoop::FrameCallback on_frame;
  Json stills = Json::array();  // a few frames kept beside the video: still_1.png ...
#ifdef HYPERFIT_SIM_HAVE_RENDER
  std::unique_ptr<OffscreenRenderer> renderer;
  const double L = chain.length() / std::max(1, chain.joints());
  const CameraSpec cam = CameraOf(s.render);
  // the current curve in red, the current junctions in green, the robot's markers
  auto render_state = [&](const ControlLoop& lp, double t) {
    std::vector<Marker> mk = CurveMarkers(lp.curve(), L);
    for (const EndFrame& e : lp.result().junctions) mk.push_back(Sphere(e.frame.p, 0.3 * L, {0.1f, 0.75f, 0.2f, 0.45f}));
    if (const Eigen::Vector3d* tip = lp.tip_target()) mk.push_back(Sphere(*tip, 0.25 * L, {0.1f, 0.8f, 0.9f, 0.8f}));
    const std::vector<Marker> moving = MovingMarkers(lp, L);
    mk.insert(mk.end(), moving.begin(), moving.end());
    char text[128];
    std::snprintf(text, sizeof text, "%s  t = %.2f s", s.name.c_str(), t);
    return renderer->Render(lp.data(), cam, mk, text);
  };
  // stills at these fractions of the run
  const double still_at[] = {0.0, 1.0 / 3, 2.0 / 3, 1.0};
  const size_t kStills = sizeof still_at / sizeof still_at[0];
  size_t next_still = 0;
  if (render) {
    const Clock::time_point a = Clock::now();
    renderer = std::make_unique<OffscreenRenderer>(loop.model(), s.render.width, s.render.height, 4000);
    fs::create_directory(staging.path("frames"));
    render_seconds += Seconds(a, Clock::now());
    on_frame = [&](const ControlLoop& lp, double t) {
      const Clock::time_point b = Clock::now();
      const Image img = render_state(lp, t);
      char name[64];
      std::snprintf(name, sizeof name, "frame_%05d.png", out.frames);
      WritePng(Join(staging.path("frames"), name), img);
      ++out.frames;
      while (next_still < kStills && t + 0.5 / s.render.fps >= still_at[next_still] * s.sim.duration) {
        std::snprintf(name, sizeof name, "still_%zu.png", ++next_still);
        WritePng(staging.path(name), img);
        stills.push_back({{"file", name}, {"time", t}});
      }
      render_seconds += Seconds(b, Clock::now());
    };
  }
#endif

  out.log = loop.Run(on_frame, render ? 1.0 / s.render.fps : 0.0);
  const SimLog& log = out.log;
  out.diverged = log.diverged;

  std::string video_note;
#ifdef HYPERFIT_SIM_HAVE_RENDER
  if (render) {
    const Clock::time_point a = Clock::now();
    WritePng(staging.path("final.png"), render_state(loop, log.rows.empty() ? 0.0 : log.rows.back()[0]));
    WriteErrorsPlot(staging.path("errors.png"), s.name, log,
                    {"kin_shape_rms", "shape_rms", "shape_max", "tip_error", "kin_tip_error"});
    if (s.render.video && out.frames > 0) video_note = EncodeVideo(staging, s.render.fps);
    render_seconds += Seconds(a, Clock::now());
    out.rendered = true;
  }
#endif
  if (!video_note.empty()) out.note = video_note;

  Json j = SummaryHead(s, log);
  j["motion"] = s.motion.type;
  j["first_solve"] = SolveReport(first, chain);
  const double period = 1 / s.control.rate_hz;
  long met = 0;
  const int met_col = log.Column("all_met");
  for (const std::vector<double>& r : log.rows) met += r[met_col] == 1;
  j["control"] = {{"rate_hz", s.control.rate_hz},
                  {"ticks", static_cast<long>(log.rows.size())},
                  {"all_met_ticks", met},
                  {"overruns", loop.overruns()},
                  {"rechosen", loop.rechosen()},
                  {"period_seconds", period}};
  j["sim"] = {{"duration", s.sim.duration},
              {"timestep", loop.model()->opt.timestep},
              {"gravity", s.sim.gravity},
              {"gravity_compensation", s.sim.gravity_compensation},
              {"steps", log.steps},
              {"simulated_time", log.sim_time}};
  // every column's median and worst over the ticks (forces: magnitudes); the targets and
  // positions are in the log
  Json ticks = Json::object();
  for (size_t c = 1; c < log.columns.size(); ++c) {
    const std::string& name = log.columns[c];
    if (name.rfind("target_", 0) == 0 || name.rfind("qpos_", 0) == 0) continue;
    ticks[name] = MedianAndWorst(log, static_cast<int>(c), name.rfind("force_", 0) == 0);
  }
  j["ticks"] = ticks;
  j["tracking_lag"] = TrackingLag(log, chain.joints(), chain.joint_name(0));
  j["warnings"] = Warnings(log);
  j["timings"] = {{"first_solve_seconds", opt.solve_seconds >= 0 ? opt.solve_seconds : first.seconds},
                  {"simulate_seconds", log.step_seconds},
                  {"render_seconds", render_seconds}};
  j["outputs"] = {{"log", "log.csv"},
                  {"frames", out.frames},
                  {"stills", stills},
                  {"final", out.rendered ? Json("final.png") : Json(nullptr)},
                  {"errors_plot", out.rendered ? Json("errors.png") : Json(nullptr)},
                  {"video", fs::exists(staging.path("video.mp4")) ? Json("video.mp4") : Json(nullptr)}};
  if (!out.note.empty()) j["outputs"]["note"] = out.note;
  out.summary = j;

  WriteFileAtomic(staging.path("log.csv"), log.ToCsv());
  WriteFileAtomic(staging.path("summary.json"), j.dump(2) + "\n");
  std::vector<std::string> names{"log.csv", "frames", "final.png", "errors.png", "video.mp4"};
  for (size_t k = 1; k <= 4; ++k) names.push_back("still_" + std::to_string(k) + ".png");
  names.push_back("summary.json");
  staging.Commit(names);
  return out;
}

}  // namespace hyperfit
