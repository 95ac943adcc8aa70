// Line charts drawn on the CPU into an Image and written as PNG (no GL context, no dependency
// beyond the overlay font and png_io): a column of panels, each with its own y axis, optionally
// sharing one x axis (time histories such as a J-turn's roll angle, yaw rate and lateral
// acceleration), and log-log panels with many series (work-precision diagrams).
//
// Conventions:
// - A Figure is a column of Panels, top to bottom; a Panel has a title, an x and a y Axis and its
//   Series (a polyline through the points (x[i], y[i]) in order, with optional markers).
// - A point is shown when both its coordinates are finite and, on a log axis, > 0. Any other point
//   breaks the polyline (a gap) and takes no part in the automatic ranges; a shown point between
//   two gaps is drawn as a dot the width of the line.
// - Automatic ranges span the shown points plus 4 % of the span at each end, in decades on a log
//   axis (a single value v is widened first: to v ± 10 % of |v|, 0 to ±1, on a log axis by half a
//   decade each side). A log range is then rounded out to whole decades when it spans at least 3
//   decades, to 1, 2 or 5 × 10^k when it spans 1 to 3, and not at all below one decade. A set
//   limit is kept as it is. The y range only looks at points inside the x range.
// - With Figure::shared_x every panel uses the BOTTOM panel's x Axis (label, scale, limits) and
//   the x range covers the data of all panels; tick labels and the x label appear under the bottom
//   panel only, grid lines in every panel.
// - Colours: Series::rgba all zero means automatic; series i of a panel gets palette colour
//   i mod 8 (blue, orange, green, red, purple, brown, pink, cyan), and its markers are circles for
//   i < 8, then squares, diamonds and triangles. An explicit colour with alpha 0 is taken as opaque
//   (so a three-value {r, g, b} is what it looks like).
// - Lines are 2 px wide with antialiased edges (coverage from the distance to the polyline);
//   markers are filled shapes about 7 px across. Both are clipped to the plot area, whose 1 px
//   black frame is drawn over them.
// - Pixel coordinates are continuous with row 0 at the top: pixel (c, r) covers [c, c+1) × [r, r+1)
//   and its centre is (c + 0.5, r + 0.5). An axis minimum maps to the centre of the frame's
//   left column (x) or bottom row (y), the maximum to the centre of the right column or top row;
//   log axes are linear in log10 of the value.
// - Text uses the overlay's 5×7 bitmap font (render/overlay.hpp), which cannot rotate: the y axis
//   label is written horizontally above the top left corner of its panel.
// - The legend (labelled series only) goes in the corner of the plot area with the least ink.
// - The image is a function of the Figure alone: the same Figure gives the same bytes.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "render/image.hpp"

namespace loopsim::render {

struct Series {
  std::string label;                 // in the legend; an empty label leaves the series out of it
  std::vector<double> x, y;          // equal sizes
  std::array<std::uint8_t, 4> rgba{};  // all zero: the palette colour of the series' index
  bool markers = false;              // a filled marker at every shown point
  bool line = true;                  // the polyline through the shown points
};

struct Axis {
  std::string label;                 // with its unit, e.g. "roll angle [deg]"
  bool log = false;                  // base 10
  std::optional<double> min, max;    // unset: automatic (see above); set: finite, min < max, > 0 on log
};

struct Panel {
  std::string title;
  Axis x, y;
  std::vector<Series> series;
  bool legend = true;
};

struct Figure {
  std::string title;
  int width = 900;
  int height = 0;                    // 0: a 300 px high plot area per panel plus the margins
  std::vector<Panel> panels;         // at least one, top to bottom
  bool shared_x = true;
  int text_scale = 1;                // 1 or 2: font pixel size of all text (the figure title: twice)
};

// Where one panel's plot area landed and how it maps data to pixels (see the conventions above).
struct PanelLayout {
  int left = 0, top = 0, width = 0, height = 0;    // the framed plot area, frame included
  double x_min = 0, x_max = 1, y_min = 0, y_max = 1;  // axis ranges in data units
  bool x_log = false, y_log = false;
  std::vector<double> x_ticks, y_ticks;           // data values of the grid lines (labelled ticks)

  // Continuous pixel coordinates of a data value; NaN for a value the axis cannot show.
  double column(double x) const;
  double row(double y) const;
};

// Validates the figure and computes its layout. Throws std::invalid_argument with a message
// naming the panel (and series) for: no panels; x.size() != y.size(); a log axis without a single
// finite value > 0; explicit limits that are not finite, not increasing, or <= 0 on a log axis; a
// text_scale other than 1 or 2; an image too small for its panels.
std::vector<PanelLayout> layout_figure(const Figure& f);

// The figure on a white opaque background, width × height (height as computed when 0). Throws as
// layout_figure does.
Image draw_figure(const Figure& f);

// draw_figure then write_png (RenderError when the file cannot be written).
void write_figure_png(const std::string& path, const Figure& f);

// Tick values, exposed for testing.
// About target_count values k · step, step = 1, 2 or 5 × 10^n (the one nearest to
// (hi - lo) / target_count on a log scale), all inside [lo, hi]. lo > hi is swapped; lo == hi (a
// span below 1e-12 of the magnitude) is widened to lo ± 10 % of |lo|, or ±1 for 0. Empty for
// non-finite bounds.
std::vector<double> nice_ticks(double lo, double hi, int target_count);
// The decades 10^k inside [lo, hi] (lo, hi > 0; empty otherwise).
std::vector<double> log_ticks(double lo, double hi);
// A tick label with the decimals the step needs: (0.5, 0.1) -> "0.5", (1, 0.2) -> "1.0",
// (10, 5) -> "10", (-2.5, 0.5) -> "-2.5"; values of magnitude >= 1e6 or below 1e-4 in exponent
// form with the trailing zeros of the mantissa dropped: (1e-6, 1e-6) -> "1e-06",
// (1.5e-9, 5e-10) -> "1.5e-09". |v| below 1e-9 step counts as zero: (0, 0.2) -> "0.0", never "-0.0".
// A step that is not finite and > 0 is replaced by |v| (or 1 for v = 0).
std::string format_tick(double v, double step);

}  // namespace loopsim::render
