#include "host/report/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include <Eigen/Geometry>

namespace er {
namespace {

std::string Num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

std::string Tick(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", std::abs(v) < 1e-12 ? 0.0 : v);
  return b;
}

// Ticks at 1, 2 or 5 x 10^n covering [lo, hi].
std::vector<double> NiceTicks(double lo, double hi, int want = 6) {
  std::vector<double> t;
  if (!(hi > lo)) return {lo};
  const double raw = (hi - lo) / want;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  double step = p;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (raw <= m * p) {
      step = m * p;
      break;
    }
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step) t.push_back(v);
  return t;
}

struct Frame {
  double left = 60, right = 20, top = 36, bottom = 48;
  int width = 0, height = 0;
  double x0 = 0, x1 = 1, y0 = 0, y1 = 1;
  double X(double x) const { return left + (x - x0) / (x1 - x0) * (width - left - right); }
  double Y(double y) const { return height - bottom - (y - y0) / (y1 - y0) * (height - top - bottom); }
};

std::string Header(int w, int h) {
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(w) + "\" height=\"" +
         std::to_string(h) + "\" viewBox=\"0 0 " + std::to_string(w) + " " + std::to_string(h) +
         "\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
}

std::string Text(double x, double y, const std::string& s, const char* anchor = "middle", int size = 12,
                 const std::string& extra = "") {
  return "<text x=\"" + Num(x) + "\" y=\"" + Num(y) + "\" text-anchor=\"" + anchor + "\" font-size=\"" +
         std::to_string(size) + "\"" + extra + ">" + XmlEscape(s) + "</text>\n";
}

std::string Axes(const Frame& f, const std::string& title, const std::string& xl, const std::string& yl,
                 const std::vector<double>& xt, const std::vector<double>& yt) {
  std::string s;
  s += Text(f.width / 2.0, 20, title, "middle", 14, " font-weight=\"bold\"");
  for (double v : yt) {
    s += "<line x1=\"" + Num(f.left) + "\" x2=\"" + Num(f.width - f.right) + "\" y1=\"" + Num(f.Y(v)) +
         "\" y2=\"" + Num(f.Y(v)) + "\" stroke=\"#ddd\"/>\n";
    s += Text(f.left - 6, f.Y(v) + 4, Tick(v), "end");
  }
  for (double v : xt) s += Text(f.X(v), f.height - f.bottom + 16, Tick(v));
  s += "<rect x=\"" + Num(f.left) + "\" y=\"" + Num(f.top) + "\" width=\"" + Num(f.width - f.left - f.right) +
       "\" height=\"" + Num(f.height - f.top - f.bottom) + "\" fill=\"none\" stroke=\"#333\"/>\n";
  s += Text((f.left + f.width - f.right) / 2, f.height - 10, xl);
  s += Text(14, (f.top + f.height - f.bottom) / 2, yl, "middle", 12,
            " transform=\"rotate(-90 14 " + Num((f.top + f.height - f.bottom) / 2) + ")\"");
  return s;
}

}  // namespace

std::string XmlEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}

std::string LineChartSvg(const LineChart& c) {
  Frame f;
  f.width = c.width;
  f.height = c.height;
  double xmin = std::numeric_limits<double>::infinity(), xmax = -xmin, ymin = xmin, ymax = -xmin;
  for (const PlotSeries& s : c.series)
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.x[i]) || !std::isfinite(s.y[i])) continue;
      xmin = std::min(xmin, s.x[i]), xmax = std::max(xmax, s.x[i]);
      ymin = std::min(ymin, s.y[i]), ymax = std::max(ymax, s.y[i]);
    }
  if (!std::isfinite(xmin)) xmin = 0, xmax = 1, ymin = 0, ymax = 1;
  if (xmax <= xmin) xmax = xmin + 1;
  if (c.y_min < c.y_max) {
    ymin = c.y_min, ymax = c.y_max;
  } else {
    if (ymin >= 0) ymin = 0;
    if (ymax <= ymin) ymax = ymin + 1;
    ymax += 0.05 * (ymax - ymin);
  }
  f.x0 = xmin, f.x1 = xmax, f.y0 = ymin, f.y1 = ymax;
  std::string out = Header(c.width, c.height);
  out += Axes(f, c.title, c.x_label, c.y_label, NiceTicks(xmin, xmax), NiceTicks(ymin, ymax, 5));
  double legend_y = f.top + 14;
  for (const PlotSeries& s : c.series) {
    std::string pts;
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      if (!std::isfinite(s.y[i])) continue;
      pts += Num(f.X(s.x[i])) + "," + Num(f.Y(std::clamp(s.y[i], ymin, ymax))) + " ";
      if (s.markers)
        out += "<circle cx=\"" + Num(f.X(s.x[i])) + "\" cy=\"" + Num(f.Y(std::clamp(s.y[i], ymin, ymax))) +
               "\" r=\"2.5\" fill=\"" + s.colour + "\"/>\n";
    }
    if (s.line)
      out += "<polyline points=\"" + pts + "\" fill=\"none\" stroke=\"" + s.colour + "\" stroke-width=\"1.8\"/>\n";
    if (!s.label.empty()) {
      out += "<line x1=\"" + Num(f.width - f.right - 150) + "\" x2=\"" + Num(f.width - f.right - 130) +
             "\" y1=\"" + Num(legend_y - 4) + "\" y2=\"" + Num(legend_y - 4) + "\" stroke=\"" + s.colour +
             "\" stroke-width=\"3\"/>\n";
      out += Text(f.width - f.right - 125, legend_y, s.label, "start");
      legend_y += 16;
    }
  }
  return out + "</svg>\n";
}

std::string BarChartSvg(const BarChart& c) {
  Frame f;
  f.width = c.width;
  f.height = c.height;
  const std::size_t n = c.values.size();
  double vmax = 0;
  for (double v : c.values) vmax = std::max(vmax, v);
  if (vmax <= 0) vmax = 1;
  f.x0 = 0, f.x1 = std::max<double>(1, static_cast<double>(n)), f.y0 = 0, f.y1 = vmax * 1.05;
  std::string out = Header(c.width, c.height);
  out += Axes(f, c.title, c.x_label, c.y_label, {}, NiceTicks(0, f.y1, 5));
  const double bw = (f.X(1) - f.X(0));
  const std::size_t label_every = std::max<std::size_t>(1, n / 20);
  for (std::size_t i = 0; i < n; ++i) {
    const double x = f.X(static_cast<double>(i)), y = f.Y(c.values[i]);
    const std::string col = i < c.colours.size() ? c.colours[i] : "#4c72b0";
    out += "<rect x=\"" + Num(x + 0.1 * bw) + "\" y=\"" + Num(y) + "\" width=\"" + Num(0.8 * bw) + "\" height=\"" +
           Num(f.Y(0) - y) + "\" fill=\"" + col + "\"><title>" + XmlEscape(i < c.labels.size() ? c.labels[i] : "") +
           ": " + Tick(c.values[i]) + "</title></rect>\n";
    if (i < c.labels.size() && i % label_every == 0) out += Text(x + bw / 2, f.height - f.bottom + 16, c.labels[i]);
  }
  return out + "</svg>\n";
}

std::string Scatter3dSvg(const Scatter3d& c) {
  // Orthographic view: turn about the vertical (third) axis by the azimuth, tilt by the elevation.
  const double az = c.azimuth_deg * M_PI / 180, el = c.elevation_deg * M_PI / 180;
  const Eigen::Matrix3d R = (Eigen::AngleAxisd(el, Eigen::Vector3d::UnitX()) *
                             Eigen::AngleAxisd(az, Eigen::Vector3d::UnitZ())).toRotationMatrix();
  // Looking along view y: screen x = view x, screen up = view z.
  auto view = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = R * p;
    return Eigen::Vector2d(q.x(), q.z());
  };
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const auto& s : c.series)
    for (const auto& p : s.points) lo = lo.cwiseMin(p), hi = hi.cwiseMax(p);
  if (!std::isfinite(lo.x())) lo.setZero(), hi.setOnes();
  // Each axis scaled to the same box so the three dimensions are readable, as in Figure 6.
  const Eigen::Vector3d centre = (lo + hi) / 2, half = ((hi - lo) / 2).cwiseMax(1e-9);
  auto norm = [&](const Eigen::Vector3d& p) { return Eigen::Vector3d((p - centre).cwiseQuotient(half)); };
  const double scale = 0.36 * std::min(c.width, c.height - 40);
  const double cx = c.width / 2.0, cy = (c.height + 30) / 2.0;
  auto screen = [&](const Eigen::Vector3d& unit) {
    const Eigen::Vector2d v = view(unit);
    return Eigen::Vector2d(cx + scale * v.x(), cy - scale * v.y());
  };
  std::string out = Header(c.width, c.height);
  out += Text(c.width / 2.0, 20, c.title, "middle", 14, " font-weight=\"bold\"");
  // The box's three axes from its corner (-1, -1, -1).
  const Eigen::Vector3d o(-1, -1, -1);
  for (int a = 0; a < 3; ++a) {
    Eigen::Vector3d e = o;
    e[a] = 1.15;
    const Eigen::Vector2d p0 = screen(o), p1 = screen(e);
    out += "<line x1=\"" + Num(p0.x()) + "\" y1=\"" + Num(p0.y()) + "\" x2=\"" + Num(p1.x()) + "\" y2=\"" +
           Num(p1.y()) + "\" stroke=\"#333\" stroke-width=\"1.2\"/>\n";
    char range[64];
    std::snprintf(range, sizeof range, " [%.3g, %.3g]", lo[a], hi[a]);
    out += Text(p1.x(), p1.y() - 4, (a < static_cast<int>(c.axis_labels.size()) ? c.axis_labels[a] : "") + range);
  }
  // Floor grid (third axis = -1) for depth.
  for (double t = -1; t <= 1.001; t += 0.5)
    for (int a = 0; a < 2; ++a) {
      Eigen::Vector3d p(-1, -1, -1), q(1, 1, -1);
      p[a] = q[a] = t;
      const Eigen::Vector2d s0 = screen(p), s1 = screen(q);
      out += "<line x1=\"" + Num(s0.x()) + "\" y1=\"" + Num(s0.y()) + "\" x2=\"" + Num(s1.x()) + "\" y2=\"" +
             Num(s1.y()) + "\" stroke=\"#e4e4e4\"/>\n";
    }
  double legend_y = 40;
  for (const auto& s : c.series) {
    if (s.line && s.points.size() > 1) {
      std::string pts;
      for (const auto& p : s.points) {
        const Eigen::Vector2d q = screen(norm(p));
        pts += Num(q.x()) + "," + Num(q.y()) + " ";
      }
      out += "<polyline points=\"" + pts + "\" fill=\"none\" stroke=\"" + s.colour + "\" stroke-width=\"0.8\" opacity=\"0.6\"/>\n";
    }
    auto mark = [&](const Eigen::Vector2d& q) {
      if (s.marker == '+')
        return "<path d=\"M" + Num(q.x() - 3.5) + " " + Num(q.y()) + "h7M" + Num(q.x()) + " " + Num(q.y() - 3.5) +
               "v7\" stroke=\"" + s.colour + "\" stroke-width=\"1.3\"/>\n";
      if (s.marker == 'o')
        return "<circle cx=\"" + Num(q.x()) + "\" cy=\"" + Num(q.y()) + "\" r=\"3\" fill=\"" + s.colour + "\"/>\n";
      return "<rect x=\"" + Num(q.x() - 3.5) + "\" y=\"" + Num(q.y() - 3.5) + "\" width=\"7\" height=\"7\" fill=\"none\" stroke=\"" +
             s.colour + "\" stroke-width=\"1.5\"/>\n";
    };
    for (const auto& p : s.points) out += mark(screen(norm(p)));
    if (!s.label.empty()) {
      out += mark(Eigen::Vector2d(16, legend_y - 4));
      out += Text(26, legend_y, s.label, "start");
      legend_y += 16;
    }
  }
  return out + "</svg>\n";
}

}  // namespace er
