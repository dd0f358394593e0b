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
  return name == "solve_seconds" || name == "overrun" || name.rfind("mpi_", 0) == 0;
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

// ---- the figure-grade stills (final.png, still_<k>.png): top and side views with a legend ----

constexpr int kStillWidth = 1280, kStillHeight = 960;

// The still's size: kStillWidth x kStillHeight, smaller (4:3) if the model's offscreen
// buffer is.
std::pair<int, int> StillSize(const mjModel* m) {
  int w = std::min(kStillWidth, m->vis.global.offwidth);
  w = std::min(w, m->vis.global.offheight * 4 / 3);
  return {w, w * 3 / 4};
}

const std::array<float, 4> kCurveRgba{0.85f, 0.05f, 0.05f, 1};
const std::array<float, 4> kSegmentEndRgba{0.05f, 0.7f, 0.15f, 0.5f};
const std::array<float, 4> kModuleEndRgba{0.95f, 0.0f, 0.8f, 1};
const std::array<float, 4> kTipTargetRgba{0.0f, 0.75f, 0.9f, 0.7f};
// links of odd and even modules; yaw links dark, the other links a lighter shade of the same
const std::array<float, 4> kOddYaw{0.02f, 0.14f, 0.5f, 1}, kOddOther{0.2f, 0.42f, 0.9f, 1};
const std::array<float, 4> kEvenYaw{0.1f, 0.1f, 0.1f, 1}, kEvenOther{0.45f, 0.45f, 0.45f, 1};

// What a still shows: the desired curve, the segment ends (Eq. 1 points), the module ends
// and the tip targets, on top of the robot.
struct StillContent {
  const Backbone* curve = nullptr;
  std::vector<Eigen::Vector3d> segment_ends, module_ends, tip_targets;
  std::string title;
};

template <class Sim>
std::vector<std::array<float, 4>> ModuleColours(const Sim& sim) {
  const Chain& ch = sim.chain();
  std::vector<std::array<float, 4>> rgba(sim.model()->nbody, std::array<float, 4>{0, 0, 0, -1});
  const int per = std::max(1, ch.joints() / std::max(1, sim.modules()));
  for (int i = 0; i < ch.joints(); ++i) {
    const int b = ch.body(i);
    if (b < 0 || b >= sim.model()->nbody) continue;
    const Eigen::Vector3d& u = ch.axis(i);
    const bool yaw = std::abs(u.z()) >= std::abs(u.y()) && std::abs(u.z()) >= std::abs(u.x());
    const bool odd = (i / per) % 2 == 0;  // module 1, 3, ...
    rgba[b] = odd ? (yaw ? kOddYaw : kOddOther) : (yaw ? kEvenYaw : kEvenOther);
  }
  return rgba;
}

// 1, 2 or 5 times a power of ten, the largest not above x
double NiceBelow(double x) {
  const double p = std::pow(10.0, std::floor(std::log10(x)));
  for (double k : {5.0, 2.0, 1.0})
    if (k * p <= x) return k * p;
  return p;
}

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

template <class Sim>
Image RenderStill(OffscreenRenderer& r, const Sim& sim, const StillContent& c, double t) {
  const double L = sim.chain().length() / std::max(1, sim.chain().joints());
  const int W = r.width(), H = r.height();
  // the markers, each in its layer in front of the robot
  std::vector<Marker> mk;
  std::vector<Eigen::Vector3d> pts;
  const Backbone& curve = *c.curve;
  const int stride = std::max(1, curve.size() / 400);
  for (int i = 0; i < curve.size(); i += stride) {
    const int j = std::min(curve.size() - 1, i + stride);
    pts.push_back(curve.point(i));
    if (j == i) break;
    const Eigen::Vector3d a = curve.point(i), b = curve.point(j);
    const double len = (b - a).norm();
    if (len < 1e-12) continue;
    Marker m;
    m.type = mjGEOM_CAPSULE;
    m.pos = 0.5 * (a + b);
    m.R = FrameWithZ(b - a, Eigen::Vector3d::UnitX());
    m.size = Eigen::Vector3d(0.035 * L, 0.035 * L, 0.5 * len);
    m.rgba = kCurveRgba;
    m.layer = 1;
    mk.push_back(m);
  }
  pts.push_back(curve.point(curve.size() - 1));
  auto dots = [&](const std::vector<Eigen::Vector3d>& ps, double radius, std::array<float, 4> rgba, int layer) {
    for (const Eigen::Vector3d& p : ps) {
      Marker m = Sphere(p, radius, rgba);
      m.layer = layer;
      mk.push_back(m);
      pts.push_back(p);
    }
  };
  dots(c.segment_ends, 0.24 * L, kSegmentEndRgba, 2);
  dots(c.tip_targets, 0.2 * L, kTipTargetRgba, 2);
  dots(c.module_ends, 0.1 * L, kModuleEndRgba, 3);
  for (int i = 0; i < sim.chain().joints(); ++i) pts.push_back(sim.JointAnchor(i));
  pts.push_back(sim.TipPosition());

  Eigen::Vector3d lo = pts[0], hi = pts[0];
  for (const Eigen::Vector3d& p : pts) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3d mid = 0.5 * (lo + hi), ext = hi - lo;
  // the longer horizontal extent runs across both views; the side view looks at it from the
  // bottom edge of the top view (third-angle projection)
  const bool along_x = ext.x() >= ext.y();
  const double eh = along_x ? ext.x() : ext.y(), ev = along_x ? ext.y() : ext.x(), ez = ext.z();
  // heights far below the length are scaled up in the side view so that a sag shows (a
  // scene flat to round-off stays at scale 1)
  double zk = 1;
  if (ez < 0.05 * eh && ez > 1e-6 * eh)
    for (double k : {200.0, 100.0, 50.0, 20.0, 10.0, 5.0, 2.0})
      if (k * ez <= 0.1 * eh) {
        zk = k;
        break;
      }
  const double pad = 0.8 * L;
  const double wu = eh + 2 * pad, top_v = ev + 2 * pad, side_v = zk * ez + 2 * pad;

  // layout: title band, the views, the legend band
  const int margin = 12, gap = 12;
  const int line = r.TextHeight() + 6;
  const int title_h = r.TextHeight(true) + 10;
  // the legend's entries: swatches and a label each, then the scale bar
  struct Entry {
    std::vector<std::array<float, 4>> swatches;
    int swatch_h;
    std::string label;
  };
  std::vector<Entry> entries;
  const bool several = sim.modules() > 1;
  entries.push_back({{kOddYaw, kOddOther}, 14,
                     several ? "robot, modules 1, 3, ... (dark: yaw links, light: pitch or roll links)"
                             : "robot (dark: yaw links, light: pitch or roll links)"});
  if (several) entries.push_back({{kEvenYaw, kEvenOther}, 14, "robot, modules 2, 4, ..."});
  entries.push_back({{kCurveRgba}, 4, "desired curve"});
  entries.push_back({{kSegmentEndRgba}, 14, "segment ends (Eq. 1 points)"});
  entries.push_back({{kModuleEndRgba}, 8, "module ends (robot)"});
  if (!c.tip_targets.empty()) entries.push_back({{kTipTargetRgba}, 14, "tip target"});
  auto entry_width = [&](const Entry& e) {
    const int n = static_cast<int>(e.swatches.size());
    return 16 * n + 4 * (n - 1) + 8 + r.TextWidth(e.label);
  };
  const std::string bar_text = " model units (a link is " + Fmt(L) + "), both views";
  // rows the legend takes (the scale bar at its widest)
  int legend_rows = 1;
  {
    int x = margin;
    std::vector<int> widths;
    for (const Entry& e : entries) widths.push_back(entry_width(e));
    widths.push_back((W - 2 * margin) / 5 + 10 + r.TextWidth("5000" + bar_text));
    for (int w : widths) {
      if (x + w > W - margin && x > margin) {
        x = margin;
        ++legend_rows;
      }
      x += w + 24;
    }
  }
  const int legend_h = legend_rows * line + 2 * margin;
  const int ax = margin, ay = title_h + 4, aw = W - 2 * margin, ah = H - title_h - 4 - legend_h - margin;
  const double s_stacked = std::min(aw / wu, (ah - gap) / (top_v + side_v));
  const double s_side = std::min((aw - gap) / (2 * wu), ah / std::max(top_v, side_v));
  const bool stacked = s_stacked >= s_side;
  const double s = stacked ? s_stacked : s_side;  // pixels per model unit, both views
  FigureView top, side;
  if (stacked) {
    const int spare = ah - gap - static_cast<int>(std::floor((top_v + side_v) * s));
    top.left = ax, top.top = ay, top.width = aw, top.height = static_cast<int>(top_v * s) + spare / 2;
    side.left = ax, side.top = top.top + top.height + gap, side.width = aw;
    side.height = ah - top.height - gap;
  } else {
    const int w2 = (aw - gap) / 2;
    top.left = ax, top.top = ay, top.width = w2, top.height = ah;
    side.left = ax + w2 + gap, side.top = ay, side.width = aw - w2 - gap, side.height = ah;
  }
  top.center = mid;
  top.forward = Eigen::Vector3d(0, 0, -1);
  top.up = along_x ? Eigen::Vector3d(0, 1, 0) : Eigen::Vector3d(-1, 0, 0);
  top.half_height = 0.5 * top.height / s;
  top.depth = 0.5 * ez + pad;
  side.center = mid;
  side.forward = along_x ? Eigen::Vector3d(0, 1, 0) : Eigen::Vector3d(-1, 0, 0);
  side.up = Eigen::Vector3d(0, 0, 1);
  side.half_height = 0.5 * side.height / s;
  side.depth = 0.5 * ev + pad;
  side.z_scale = zk;

  Figure fig;
  fig.views = {top, side};
  fig.body_rgba = ModuleColours(sim);
  const std::array<float, 3> ink{0.1f, 0.1f, 0.1f}, grey{0.35f, 0.35f, 0.35f};
  auto frame = [&](const FigureView& v) {
    const std::array<float, 4> k{0.6f, 0.6f, 0.6f, 1};
    fig.rects.push_back({v.left, v.top, v.width, 1, k});
    fig.rects.push_back({v.left, v.top + v.height - 1, v.width, 1, k});
    fig.rects.push_back({v.left, v.top, 1, v.height, k});
    fig.rects.push_back({v.left + v.width - 1, v.top, 1, v.height, k});
  };
  frame(top);
  frame(side);
  const std::string h = along_x ? "x" : "y";
  fig.texts.push_back({top.left + 8, top.top + 6,
                       std::string("TOP VIEW (looking down -z): ") + h + " to the right, " + (along_x ? "y" : "-x") + " up",
                       grey, false});
  std::string side_label = std::string("SIDE VIEW (looking along ") + (along_x ? "+y" : "-x") + "): " + h +
                           " to the right, z up";
  if (zk > 1) side_label += ", heights x" + Fmt(zk) + " (thickness true)";
  fig.texts.push_back({side.left + 8, side.top + 6, side_label, zk > 1 ? std::array<float, 3>{0.7f, 0.1f, 0.1f} : grey,
                       false});
  char title[256];
  std::snprintf(title, sizeof title, "%s   t = %.2f s", c.title.c_str(), t);
  fig.texts.push_back({margin, 5, title, ink, true});

  // legend: swatches and labels flowing over the rows, then the scale bar
  const int ly = H - legend_h;
  fig.rects.push_back({0, ly, W, legend_h, {0.94f, 0.94f, 0.94f, 1}});
  fig.rects.push_back({0, ly, W, 1, {0.6f, 0.6f, 0.6f, 1}});
  int x = margin, row = 0;
  auto place = [&](int width) {
    if (x + width > W - margin && x > margin) {
      x = margin;
      ++row;
    }
    const int at = x;
    x += width + 24;
    return at;
  };
  for (const Entry& e : entries) {
    const int at = place(entry_width(e));
    const int y = ly + margin + row * line;
    for (size_t k = 0; k < e.swatches.size(); ++k) {
      std::array<float, 4> rgba = e.swatches[k];
      rgba[3] = std::max(rgba[3], 0.75f);
      fig.rects.push_back({at + 20 * static_cast<int>(k), y + (line - 6 - e.swatch_h) / 2, 16, e.swatch_h, rgba});
    }
    const int n = static_cast<int>(e.swatches.size());
    fig.texts.push_back({at + 16 * n + 4 * (n - 1) + 8, y, e.label, ink, false});
  }
  // the scale bar, same in both views
  const double bar = NiceBelow(0.2 * aw / s);
  const int bar_px = static_cast<int>(std::lround(bar * s));
  const std::string bar_label = Fmt(bar) + bar_text;
  const int at = place(bar_px + 10 + r.TextWidth(bar_label));
  const int y = ly + margin + row * line;
  const std::array<float, 4> k{0.05f, 0.05f, 0.05f, 1};
  fig.rects.push_back({at, y + line / 2 - 3, bar_px, 4, k});
  fig.rects.push_back({at, y + 2, 2, line - 8, k});
  fig.rects.push_back({at + bar_px - 2, y + 2, 2, line - 8, k});
  fig.texts.push_back({at + bar_px + 10, y, bar_label, ink, false});
  return r.RenderFigure(sim.data(), fig, mk);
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

// the summary's list of the run's files (null for those not written; a moving run's stills)
// and the run's note
Json OutputsOf(const RunOutcome& out, const Staging& staging, const Json& stills = nullptr) {
  Json o = {{"log", "log.csv"}, {"frames", out.frames}};
  if (!stills.is_null()) o["stills"] = stills;
  o.update({{"final", out.rendered ? Json("final.png") : Json(nullptr)},
            {"errors_plot", out.rendered ? Json("errors.png") : Json(nullptr)},
            {"video", fs::exists(staging.path("video.mp4")) ? Json("video.mp4") : Json(nullptr)}});
  if (!out.note.empty()) o["note"] = out.note;
  return o;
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
    {
      const auto [w, h] = StillSize(sim.model());
      OffscreenRenderer still(sim.model(), w, h, 4000);
      StillContent c;
      c.curve = &sim.curve();
      c.title = s.name;
      const Segmentation& seg = sim.result().segmentation;
      for (size_t j = 0; j < seg.frames.size(); ++j)
        if (j == 0 || (j - 1 < seg.end_index.size() && seg.end_index[j - 1] >= 0)) c.segment_ends.push_back(seg.frames[j].p);
      for (int j = 1; j <= sim.modules(); ++j) c.module_ends.push_back(sim.JunctionPosition(j));
      for (const TipTarget& tt : s.sim.tip_targets) c.tip_targets.push_back(tt.pos);
      WritePng(staging.path("final.png"), RenderStill(still, sim, c, log.sim_time));
    }
    if (s.render.video && out.frames > 0) video_note = EncodeVideo(staging, s.render.fps);
    render_seconds += Seconds(a, Clock::now());
    out.rendered = true;
  }
#endif
  if (!video_note.empty()) out.note = video_note;

  // summary
  Json j = SummaryHead(s, log);
  j["solver"] = SolveReport(result, chain, false);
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
  // the errors' final and peak values; the joints' columns are in the log only
  Json fin = Json::object(), peak = Json::object();
  const int errors_end = log.Column("failed_modules") + 1;
  for (int c = 1; c < errors_end; ++c) {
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
  // wall and CPU times: timing.json, apart from the summary (which a rerun reproduces)
  const double solve_seconds = opt.solve_seconds >= 0 ? opt.solve_seconds : result.seconds;
  Json timing = TimingHead(s);
  timing["solver"] = SolveTimings(result);
  timing["timings"] = {{"solve_seconds", solve_seconds},
                       {"simulate_seconds", log.step_seconds},
                       {"render_seconds", render_seconds},
                       {"steps_per_second", log.step_seconds > 0 ? log.steps / log.step_seconds : 0.0}};
  j["outputs"] = OutputsOf(out, staging);
  if (opt.extend) opt.extend(log, &j, &timing);
  out.summary = j;
  out.timing = timing;

  WriteRunFiles(staging, log, &out);
  staging.Commit({"log.csv", "frames", "final.png", "errors.png", "video.mp4", "timing.json", "summary.json"});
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
  if (opt.extra_row) loop.AddColumns(opt.extra_columns, opt.extra_row);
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
  // the figure-grade stills: the current curve, junctions and tip target
  std::unique_ptr<OffscreenRenderer> still_renderer;
  auto still_of = [&](const ControlLoop& lp, double t) {
    StillContent c;
    c.curve = &lp.curve();
    c.title = s.name;
    for (const EndFrame& e : lp.result().junctions) c.segment_ends.push_back(e.frame.p);
    for (int j = 1; j <= lp.modules(); ++j) c.module_ends.push_back(lp.JunctionPosition(j));
    if (const Eigen::Vector3d* tip = lp.tip_target()) c.tip_targets.push_back(*tip);
    return RenderStill(*still_renderer, lp, c, t);
  };
  // stills at these fractions of the run
  const double still_at[] = {0.0, 1.0 / 3, 2.0 / 3, 1.0};
  const size_t kStills = sizeof still_at / sizeof still_at[0];
  size_t next_still = 0;
  if (render) {
    const Clock::time_point a = Clock::now();
    renderer = std::make_unique<OffscreenRenderer>(loop.model(), s.render.width, s.render.height, 4000);
    const auto [w, h] = StillSize(loop.model());
    still_renderer = std::make_unique<OffscreenRenderer>(loop.model(), w, h, 4000);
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
        WritePng(staging.path(name), still_of(lp, t));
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
    WritePng(staging.path("final.png"), still_of(loop, log.rows.empty() ? 0.0 : log.rows.back()[0]));
    if (s.render.video && out.frames > 0) video_note = EncodeVideo(staging, s.render.fps);
    render_seconds += Seconds(a, Clock::now());
    out.rendered = true;
  }
#endif
  if (!video_note.empty()) out.note = video_note;

  Json j = SummaryHead(s, log);
  j["motion"] = s.motion.type;
  j["first_solve"] = SolveReport(first, chain, false);
  const double period = 1 / s.control.rate_hz;
  long met = 0;
  const int met_col = log.Column("all_met");
  for (const std::vector<double>& r : log.rows) met += r[met_col] == 1;
  j["control"] = {{"rate_hz", s.control.rate_hz},
                  {"ticks", static_cast<long>(log.rows.size())},
                  {"all_met_ticks", met},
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
  // (the columns measured against the wall clock go to timing.json)
  Json ticks = Json::object(), wall_ticks = Json::object();
  for (size_t c = 1; c < log.columns.size(); ++c) {
    const std::string& name = log.columns[c];
    if (name.rfind("target_", 0) == 0 || name.rfind("qpos_", 0) == 0) continue;
    (IsWallTimeColumn(name) ? wall_ticks : ticks)[name] =
        MedianAndWorst(log, static_cast<int>(c), name.rfind("force_", 0) == 0);
  }
  j["ticks"] = ticks;
  j["tracking_lag"] = TrackingLag(log, chain.joints(), chain.joint_name(0));
  j["warnings"] = Warnings(log);
  Json timing = TimingHead(s);
  timing["first_solve"] = SolveTimings(first);
  timing["control"] = {{"overruns", loop.overruns()}, {"period_seconds", period}};
  timing["ticks"] = wall_ticks;
  timing["timings"] = {{"first_solve_seconds", opt.solve_seconds >= 0 ? opt.solve_seconds : first.seconds},
                       {"simulate_seconds", log.step_seconds},
                       {"render_seconds", render_seconds}};
  j["outputs"] = OutputsOf(out, staging, stills);
  if (opt.extend) opt.extend(log, &j, &timing);
  out.summary = j;
  out.timing = timing;

  WriteRunFiles(staging, log, &out);
  std::vector<std::string> names{"log.csv", "frames", "final.png", "errors.png", "video.mp4"};
  for (size_t k = 1; k <= 4; ++k) names.push_back("still_" + std::to_string(k) + ".png");
  names.push_back("timing.json");
  names.push_back("summary.json");
  staging.Commit(names);
  return out;
}

}  // namespace hyperfit
