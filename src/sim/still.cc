#include "still.h"

#ifdef HYPERFIT_SIM_HAVE_RENDER

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>

#include "hyperfit/model/pose.h"

namespace hyperfit {

namespace {

constexpr int kStillWidth = 1280, kStillHeight = 960;
constexpr int kMargin = 12, kGap = 12;  // around the figure and its parts, between the views, pixels
constexpr int kLegendSpacing = 24;      // between the legend's items, pixels

const std::array<float, 4> kCurveRgba{0.85f, 0.05f, 0.05f, 1};
const std::array<float, 4> kSegmentEndRgba{0.05f, 0.7f, 0.15f, 0.5f};
const std::array<float, 4> kModuleEndRgba{0.95f, 0.0f, 0.8f, 1};
const std::array<float, 4> kTipTargetRgba{0.0f, 0.75f, 0.9f, 0.7f};
// links of odd and even modules; yaw links dark, the other links a lighter shade of the same
const std::array<float, 4> kOddYaw{0.02f, 0.14f, 0.5f, 1}, kOddOther{0.2f, 0.42f, 0.9f, 1};
const std::array<float, 4> kEvenYaw{0.1f, 0.1f, 0.1f, 1}, kEvenOther{0.45f, 0.45f, 0.45f, 1};
const std::array<float, 3> kInk{0.1f, 0.1f, 0.1f}, kGrey{0.35f, 0.35f, 0.35f};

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

bool IsYaw(const Eigen::Vector3d& u) { return std::abs(u.z()) >= std::abs(u.y()) && std::abs(u.z()) >= std::abs(u.x()); }

std::vector<std::array<float, 4>> ModuleColours(const Chain& ch, const RobotState& robot) {
  const int nbody = robot.model()->nbody;
  std::vector<std::array<float, 4>> rgba(nbody, std::array<float, 4>{0, 0, 0, -1});
  const int per = std::max(1, ch.joints() / std::max(1, robot.modules()));
  for (int i = 0; i < ch.joints(); ++i) {
    const int b = ch.body(i);
    if (b < 0 || b >= nbody) continue;
    const bool yaw = IsYaw(ch.axis(i));
    const bool odd = (i / per) % 2 == 0;  // module 1, 3, ...
    rgba[b] = odd ? (yaw ? kOddYaw : kOddOther) : (yaw ? kEvenYaw : kEvenOther);
  }
  return rgba;
}

// The still's markers, each in its layer in front of the robot: the desired curve as thin
// capsules, the segment ends, tip targets and module ends as dots. Adds to `pts` every point
// they show.
std::vector<Marker> ContentMarkers(const StillContent& c, double L, std::vector<Eigen::Vector3d>* pts) {
  std::vector<Marker> mk;
  const Backbone& curve = *c.curve;
  const int stride = std::max(1, curve.size() / 400);
  for (int i = 0; i < curve.size(); i += stride) {
    const int j = std::min(curve.size() - 1, i + stride);
    pts->push_back(curve.point(i));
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
  pts->push_back(curve.point(curve.size() - 1));
  auto dots = [&](const std::vector<Eigen::Vector3d>& ps, double radius, std::array<float, 4> rgba, int layer) {
    for (const Eigen::Vector3d& p : ps) {
      Marker m = Sphere(p, radius, rgba);
      m.layer = layer;
      mk.push_back(m);
      pts->push_back(p);
    }
  };
  dots(c.segment_ends, 0.24 * L, kSegmentEndRgba, 2);
  dots(c.tip_targets, 0.2 * L, kTipTargetRgba, 2);
  dots(c.module_ends, 0.1 * L, kModuleEndRgba, 3);
  return mk;
}

// What the views show, in model units: the longer horizontal extent runs across both views;
// the side view looks at it from the bottom edge of the top view (third-angle projection).
struct Extent {
  Eigen::Vector3d mid = Eigen::Vector3d::Zero();  // the centre of the points' box
  bool along_x = true;       // the longer horizontal extent is along x (else along y)
  double ev = 0, ez = 0;     // the extent across the top view, and in height
  double zk = 1;             // the side view's height scale
  double pad = 0;            // around the points in both views
  double wu = 0, top_v = 0, side_v = 0;  // across both views, up the top and the side view
};

Extent ExtentOf(const std::vector<Eigen::Vector3d>& pts, double L) {
  Eigen::Vector3d lo = pts[0], hi = pts[0];
  for (const Eigen::Vector3d& p : pts) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  Extent e;
  e.mid = 0.5 * (lo + hi);
  const Eigen::Vector3d ext = hi - lo;
  e.along_x = ext.x() >= ext.y();
  const double eh = e.along_x ? ext.x() : ext.y();
  e.ev = e.along_x ? ext.y() : ext.x();
  e.ez = ext.z();
  // heights far below the length are scaled up in the side view so that a sag shows (a
  // scene flat to round-off stays at scale 1)
  if (e.ez < 0.05 * eh && e.ez > 1e-6 * eh)
    for (double k : {200.0, 100.0, 50.0, 20.0, 10.0, 5.0, 2.0})
      if (k * e.ez <= 0.1 * eh) {
        e.zk = k;
        break;
      }
  e.pad = 0.8 * L;
  e.wu = eh + 2 * e.pad;
  e.top_v = e.ev + 2 * e.pad;
  e.side_v = e.zk * e.ez + 2 * e.pad;
  return e;
}

// One entry of the legend: swatches and a label.
struct LegendEntry {
  std::vector<std::array<float, 4>> swatches;
  int swatch_h;
  std::string label;
};

std::vector<LegendEntry> LegendEntries(bool several_modules, bool tip_targets) {
  std::vector<LegendEntry> entries;
  entries.push_back({{kOddYaw, kOddOther}, 14,
                     several_modules ? "robot, modules 1, 3, ... (dark: yaw links, light: pitch or roll links)"
                                     : "robot (dark: yaw links, light: pitch or roll links)"});
  if (several_modules) entries.push_back({{kEvenYaw, kEvenOther}, 14, "robot, modules 2, 4, ..."});
  entries.push_back({{kCurveRgba}, 4, "desired curve"});
  entries.push_back({{kSegmentEndRgba}, 14, "segment ends (Eq. 1 points)"});
  entries.push_back({{kModuleEndRgba}, 8, "module ends (robot)"});
  if (tip_targets) entries.push_back({{kTipTargetRgba}, 14, "tip target"});
  return entries;
}

// where the label of an entry with n swatches starts, from the entry's left edge
int LabelOffset(int n) { return 16 * n + 4 * (n - 1) + 8; }

int EntryWidth(const OffscreenRenderer& r, const LegendEntry& e) {
  return LabelOffset(static_cast<int>(e.swatches.size())) + r.TextWidth(e.label);
}

// Places the legend's items left to right over its rows, a new row when one does not fit.
class LegendFlow {
 public:
  explicit LegendFlow(int width) : width_(width) {}
  // the left edge of an item `w` pixels wide
  int Place(int w) {
    if (x_ + w > width_ - kMargin && x_ > kMargin) {
      x_ = kMargin;
      ++row_;
    }
    const int at = x_;
    x_ += w + kLegendSpacing;
    return at;
  }
  int row() const { return row_; }

 private:
  int width_, x_ = kMargin, row_ = 0;
};

// The rows the legend takes, its scale bar at its widest (a fifth of the views' width).
int LegendRows(const OffscreenRenderer& r, const std::vector<LegendEntry>& entries, const std::string& bar_text) {
  LegendFlow flow(r.width());
  for (const LegendEntry& e : entries) flow.Place(EntryWidth(r, e));
  flow.Place((r.width() - 2 * kMargin) / 5 + 10 + r.TextWidth("5000" + bar_text));
  return flow.row() + 1;
}

// Where the parts of a still go, pixels (rows top-down).
struct Layout {
  int line = 0;        // the height of a legend row
  int legend_top = 0, legend_h = 0;
  int views_width = 0;  // of the area the views share
  double scale = 1;    // pixels per model unit, both views
  FigureView top, side;
};

// The panes of the two views: stacked (top above side) or side by side, whichever shows them
// larger, at one scale.
void PlaceViews(const Extent& e, int ax, int ay, int aw, int ah, Layout* lay) {
  const double s_stacked = std::min(aw / e.wu, (ah - kGap) / (e.top_v + e.side_v));
  const double s_side = std::min((aw - kGap) / (2 * e.wu), ah / std::max(e.top_v, e.side_v));
  const bool stacked = s_stacked >= s_side;
  const double s = stacked ? s_stacked : s_side;
  FigureView &top = lay->top, &side = lay->side;
  if (stacked) {
    const int spare = ah - kGap - static_cast<int>(std::floor((e.top_v + e.side_v) * s));
    top.left = ax, top.top = ay, top.width = aw, top.height = static_cast<int>(e.top_v * s) + spare / 2;
    side.left = ax, side.top = top.top + top.height + kGap, side.width = aw;
    side.height = ah - top.height - kGap;
  } else {
    const int w2 = (aw - kGap) / 2;
    top.left = ax, top.top = ay, top.width = w2, top.height = ah;
    side.left = ax + w2 + kGap, side.top = ay, side.width = aw - w2 - kGap, side.height = ah;
  }
  lay->scale = s;
}

// The views' cameras: the top view looks down -z, the side view along the top view's up
// axis, both at the same scale.
void AimViews(const Extent& e, Layout* lay) {
  FigureView &top = lay->top, &side = lay->side;
  const double s = lay->scale;
  top.center = e.mid;
  top.forward = Eigen::Vector3d(0, 0, -1);
  top.up = e.along_x ? Eigen::Vector3d(0, 1, 0) : Eigen::Vector3d(-1, 0, 0);
  top.half_height = 0.5 * top.height / s;
  top.depth = 0.5 * e.ez + e.pad;
  side.center = e.mid;
  side.forward = e.along_x ? Eigen::Vector3d(0, 1, 0) : Eigen::Vector3d(-1, 0, 0);
  side.up = Eigen::Vector3d(0, 0, 1);
  side.half_height = 0.5 * side.height / s;
  side.depth = 0.5 * e.ev + e.pad;
  side.z_scale = e.zk;
}

// The layout: a title band, the views, then the legend band of `legend_rows` rows.
Layout LayOut(const OffscreenRenderer& r, const Extent& e, int legend_rows) {
  Layout lay;
  const int W = r.width(), H = r.height();
  lay.line = r.TextHeight() + 6;
  const int title_h = r.TextHeight(true) + 10;
  lay.legend_h = legend_rows * lay.line + 2 * kMargin;
  lay.legend_top = H - lay.legend_h;
  lay.views_width = W - 2 * kMargin;
  PlaceViews(e, kMargin, title_h + 4, lay.views_width, H - title_h - 4 - lay.legend_h - kMargin, &lay);
  AimViews(e, &lay);
  return lay;
}

// A thin grey frame around view v.
void AddFrame(const FigureView& v, Figure* fig) {
  const std::array<float, 4> k{0.6f, 0.6f, 0.6f, 1};
  fig->rects.push_back({v.left, v.top, v.width, 1, k});
  fig->rects.push_back({v.left, v.top + v.height - 1, v.width, 1, k});
  fig->rects.push_back({v.left, v.top, 1, v.height, k});
  fig->rects.push_back({v.left + v.width - 1, v.top, 1, v.height, k});
}

// The views' frames and labels (which way they look; a scaled height in red), the title.
void AddViewsAndTitle(const Extent& e, const Layout& lay, const std::string& title, double t, Figure* fig) {
  const FigureView &top = lay.top, &side = lay.side;
  fig->views = {top, side};
  AddFrame(top, fig);
  AddFrame(side, fig);
  const std::string h = e.along_x ? "x" : "y";
  fig->texts.push_back({top.left + 8, top.top + 6,
                        std::string("TOP VIEW (looking down -z): ") + h + " to the right, " + (e.along_x ? "y" : "-x") +
                            " up",
                        kGrey, false});
  std::string side_label = std::string("SIDE VIEW (looking along ") + (e.along_x ? "+y" : "-x") + "): " + h +
                           " to the right, z up";
  if (e.zk > 1) side_label += ", heights x" + Fmt(e.zk) + " (thickness true)";
  fig->texts.push_back({side.left + 8, side.top + 6, side_label,
                        e.zk > 1 ? std::array<float, 3>{0.7f, 0.1f, 0.1f} : kGrey, false});
  char text[256];
  std::snprintf(text, sizeof text, "%s   t = %.2f s", title.c_str(), t);
  fig->texts.push_back({kMargin, 5, text, kInk, true});
}

// The legend band: the entries' swatches and labels flowing over the rows, then the scale
// bar (the same in both views).
void AddLegend(const OffscreenRenderer& r, const std::vector<LegendEntry>& entries, const std::string& bar_text,
               const Layout& lay, Figure* fig) {
  const int ly = lay.legend_top, line = lay.line;
  fig->rects.push_back({0, ly, r.width(), lay.legend_h, {0.94f, 0.94f, 0.94f, 1}});
  fig->rects.push_back({0, ly, r.width(), 1, {0.6f, 0.6f, 0.6f, 1}});
  LegendFlow flow(r.width());
  for (const LegendEntry& e : entries) {
    const int at = flow.Place(EntryWidth(r, e));
    const int y = ly + kMargin + flow.row() * line;
    for (size_t k = 0; k < e.swatches.size(); ++k) {
      std::array<float, 4> rgba = e.swatches[k];
      rgba[3] = std::max(rgba[3], 0.75f);
      fig->rects.push_back({at + 20 * static_cast<int>(k), y + (line - 6 - e.swatch_h) / 2, 16, e.swatch_h, rgba});
    }
    fig->texts.push_back({at + LabelOffset(static_cast<int>(e.swatches.size())), y, e.label, kInk, false});
  }
  const double bar = NiceBelow(0.2 * lay.views_width / lay.scale);
  const int bar_px = static_cast<int>(std::lround(bar * lay.scale));
  const std::string bar_label = Fmt(bar) + bar_text;
  const int at = flow.Place(bar_px + 10 + r.TextWidth(bar_label));
  const int y = ly + kMargin + flow.row() * line;
  const std::array<float, 4> k{0.05f, 0.05f, 0.05f, 1};
  fig->rects.push_back({at, y + line / 2 - 3, bar_px, 4, k});
  fig->rects.push_back({at, y + 2, 2, line - 8, k});
  fig->rects.push_back({at + bar_px - 2, y + 2, 2, line - 8, k});
  fig->texts.push_back({at + bar_px + 10, y, bar_label, kInk, false});
}

}  // namespace

Marker Sphere(const Eigen::Vector3d& p, double r, std::array<float, 4> rgba) {
  Marker mk;
  mk.type = mjGEOM_SPHERE;
  mk.pos = p;
  mk.size = Eigen::Vector3d::Constant(r);
  mk.rgba = rgba;
  return mk;
}

std::pair<int, int> StillSize(const mjModel* m) {
  int w = std::min(kStillWidth, m->vis.global.offwidth);
  w = std::min(w, m->vis.global.offheight * 4 / 3);
  return {w, w * 3 / 4};
}

Image RenderStill(OffscreenRenderer& r, const Chain& chain, const RobotState& robot, const StillContent& c,
                  double t) {
  const double L = chain.length() / std::max(1, chain.joints());
  std::vector<Eigen::Vector3d> pts;
  const std::vector<Marker> markers = ContentMarkers(c, L, &pts);
  for (int i = 0; i < chain.joints(); ++i) pts.push_back(robot.JointAnchor(i));
  pts.push_back(robot.TipPosition());
  const Extent e = ExtentOf(pts, L);

  const std::vector<LegendEntry> entries = LegendEntries(robot.modules() > 1, !c.tip_targets.empty());
  const std::string bar_text = " model units (a link is " + Fmt(L) + "), both views";
  const Layout lay = LayOut(r, e, LegendRows(r, entries, bar_text));
  Figure fig;
  fig.body_rgba = ModuleColours(chain, robot);
  AddViewsAndTitle(e, lay, c.title, t, &fig);
  AddLegend(r, entries, bar_text, lay, &fig);
  return r.RenderFigure(robot.data(), fig, markers);
}

}  // namespace hyperfit

#endif  // HYPERFIT_SIM_HAVE_RENDER
