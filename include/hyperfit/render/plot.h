// Line plots (e.g. error vs time) drawn by MuJoCo's own mjvFigure/mjr_figure, offscreen.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "hyperfit/render/image.h"

namespace hyperfit {

/// One line of a plot: points (x[i], y[i]); x and y must have the same length.
struct PlotSeries {
  std::string name;              ///< legend entry (at most 99 characters are shown)
  std::vector<double> x, y;      ///< data; non-finite points are skipped
  std::array<float, 3> rgb{0, 0, 1};  ///< line colour
};

/// Labels and size of a plot.
struct PlotSpec {
  std::string title;   ///< drawn above the pane
  std::string xlabel;  ///< drawn below the x axis
  std::string ylabel;  ///< drawn at the top left (mjvFigure has no y label of its own)
  bool log_y = false;  ///< plot log10(max(y, 1e-12)); the y label then reads "log10 <ylabel>"
  int width = 800;     ///< image width in pixels
  int height = 500;    ///< image height in pixels
};

/// Renders `series` (at most mjMAXLINE lines; each is reduced to at most mjMAXLINEPNT points
/// by keeping the minimum and maximum of each of mjMAXLINEPNT/2 buckets, so spikes survive)
/// into a spec.width x spec.height image with axes, tick labels, legend and title, on a white
/// background. Uses its own OSMesa context. Throws std::runtime_error for more than mjMAXLINE
/// series, x/y of different lengths, a bad size, or a rendering failure.
Image RenderPlot(const PlotSpec& spec, const std::vector<PlotSeries>& series);

}  // namespace hyperfit
