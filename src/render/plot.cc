#include "hyperfit/render/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <utility>

#include <mujoco/mujoco.h>

#include "hyperfit/model/mujoco_util.h"
#include "hyperfit/render/gl_context.h"

namespace hyperfit {
namespace {

template <size_t N>
void CopyString(char (&dst)[N], const std::string& src) {
  std::snprintf(dst, N, "%s", src.c_str());
}

// finite points of one series, y transformed for log plots
std::vector<std::pair<double, double>> Points(const PlotSeries& s, bool log_y) {
  std::vector<std::pair<double, double>> pts;
  pts.reserve(s.x.size());
  for (size_t i = 0; i < s.x.size(); ++i) {
    double y = s.y[i];
    if (log_y && !std::isnan(y)) y = std::log10(std::max(y, 1e-12));
    if (std::isfinite(s.x[i]) && std::isfinite(y)) pts.emplace_back(s.x[i], y);
  }
  return pts;
}

// at most `max_points` points: min and max of each bucket, in their original order
std::vector<std::pair<double, double>> Downsample(const std::vector<std::pair<double, double>>& pts,
                                                  size_t max_points) {
  if (pts.size() <= max_points) return pts;
  const size_t buckets = max_points / 2;
  std::vector<std::pair<double, double>> out;
  out.reserve(2 * buckets);
  for (size_t b = 0; b < buckets; ++b) {
    const size_t lo = b * pts.size() / buckets, hi = (b + 1) * pts.size() / buckets;
    size_t imin = lo, imax = lo;
    for (size_t i = lo; i < hi; ++i) {
      if (pts[i].second < pts[imin].second) imin = i;
      if (pts[i].second > pts[imax].second) imax = i;
    }
    out.push_back(pts[std::min(imin, imax)]);
    if (imin != imax) out.push_back(pts[std::max(imin, imax)]);
  }
  return out;
}

}  // namespace

Image RenderPlot(const PlotSpec& spec, const std::vector<PlotSeries>& series) {
  InstallMujocoHandlers();
  if (series.size() > static_cast<size_t>(mjMAXLINE)) {
    throw std::runtime_error("RenderPlot: " + std::to_string(series.size()) +
                             " series, at most " + std::to_string(mjMAXLINE) + " supported");
  }
  for (const PlotSeries& s : series) {
    if (s.x.size() != s.y.size()) {
      throw std::runtime_error("RenderPlot: series '" + s.name + "' has " +
                               std::to_string(s.x.size()) + " x and " +
                               std::to_string(s.y.size()) + " y values");
    }
  }
  if (spec.width <= 0 || spec.height <= 0 || spec.width > 8192 || spec.height > 8192) {
    throw std::runtime_error("RenderPlot: invalid size " + std::to_string(spec.width) + "x" +
                             std::to_string(spec.height));
  }

  // a model with nothing in it, only to size MuJoCo's offscreen buffer
  const std::string xml = "<mujoco model=\"plot\"><visual><global offwidth=\"" +
                          std::to_string(spec.width) + "\" offheight=\"" +
                          std::to_string(spec.height) + "\"/></visual></mujoco>";
  MjModelPtr model = LoadModelFromString(xml);
  const int fontscale = spec.height >= 400 ? mjFONTSCALE_150 : mjFONTSCALE_100;
  internal::GlContext gl(model.get(), spec.width, spec.height, fontscale, "RenderPlot");

  auto fig = std::make_unique<mjvFigure>();  // ~0.8 MB: not on the stack
  mjv_defaultFigure(fig.get());
  fig->flg_legend = 0;
  for (const PlotSeries& s : series) fig->flg_legend |= !s.name.empty();
  fig->flg_ticklabel[0] = fig->flg_ticklabel[1] = 1;
  fig->flg_extend = 1;
  fig->linewidth = 2;
  fig->gridwidth = 1;
  fig->gridsize[0] = 6;
  fig->gridsize[1] = 5;
  const float white[4] = {1, 1, 1, 1};
  std::copy(white, white + 4, fig->figurergba);
  std::copy(white, white + 4, fig->panergba);
  const float legend[4] = {0.95f, 0.95f, 0.95f, 0.9f};
  std::copy(legend, legend + 4, fig->legendrgba);
  fig->textrgb[0] = fig->textrgb[1] = fig->textrgb[2] = 0.0f;
  fig->gridrgb[0] = fig->gridrgb[1] = fig->gridrgb[2] = 0.75f;
  CopyString(fig->xformat, "%.3g");
  CopyString(fig->yformat, "%.3g");
  CopyString(fig->minwidth, "-0.000");
  CopyString(fig->title, spec.title);
  CopyString(fig->xlabel, spec.xlabel);
  // MuJoCo fixes the range once every line is empty: start from the data's range instead
  for (int a = 0; a < 2; ++a) fig->range[a][0] = fig->range[a][1] = 0;

  for (size_t k = 0; k < series.size(); ++k) {
    const auto pts = Downsample(Points(series[k], spec.log_y), mjMAXLINEPNT);
    CopyString(fig->linename[k], series[k].name);
    for (int c = 0; c < 3; ++c) fig->linergb[k][c] = series[k].rgb[c];
    fig->linepnt[k] = static_cast<int>(pts.size());
    for (size_t i = 0; i < pts.size(); ++i) {
      fig->linedata[k][2 * i] = static_cast<float>(pts[i].first);
      fig->linedata[k][2 * i + 1] = static_cast<float>(pts[i].second);
    }
  }

  std::string ylabel = spec.ylabel;
  if (spec.log_y) ylabel = ylabel.empty() ? "log10 scale" : "log10 " + ylabel;

  gl.MakeCurrent();
  const mjrRect full = {0, 0, spec.width, spec.height};
  try {
    mjr_rectangle(full, 1, 1, 1, 1);
    mjr_figure(full, fig.get(), gl.con());
    if (!ylabel.empty()) {
      // top-left corner, on the title's row (mjr_text would place it relative to the pane)
      const mjrContext* con = gl.con();
      int text_width = 0;
      for (unsigned char c : ylabel) text_width += c < 127 ? con->charWidth[c] : 0;
      const int pad = con->charHeight / 4 + 2;
      const mjrRect box = {pad, spec.height - con->charHeight - pad, text_width + 2 * pad,
                           con->charHeight};
      mjr_label(box, mjFONT_NORMAL, ylabel.c_str(), 1, 1, 1, 1, 0, 0, 0, con);
    }
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("RenderPlot: ") + e.what());
  }
  Image img;
  img.width = spec.width;
  img.height = spec.height;
  img.rgb = gl.ReadTopDown();
  return img;
}

}  // namespace hyperfit
