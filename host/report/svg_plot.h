#pragma once
// The report's charts as SVG text. Written by hand because the host has no plotting library and a
// line chart, a bar chart and a projected scatter are a few hundred lines of plain text.
#include <string>
#include <vector>

#include <Eigen/Core>

namespace er {

struct PlotSeries {
  std::string label;
  std::vector<double> x, y;
  std::string colour = "#1f77b4";
  bool line = true;     // polyline through the points
  bool markers = true;  // a small circle at each point
};

struct LineChart {
  std::string title, x_label, y_label;
  std::vector<PlotSeries> series;
  int width = 480, height = 320;
  // Fixed y range when y_min < y_max, else from the data (padded, from 0 when all >= 0).
  double y_min = 0, y_max = 0;
};
std::string LineChartSvg(const LineChart& chart);

struct BarChart {
  std::string title, x_label, y_label;
  std::vector<std::string> labels;  // one per bar
  std::vector<double> values;
  std::vector<std::string> colours;  // per bar, or empty: one colour
  int width = 560, height = 300;
};
std::string BarChartSvg(const BarChart& chart);

// Points in 3D drawn through a fixed oblique view (azimuth, elevation), with the three axes.
struct Scatter3dSeries {
  std::string label;
  std::vector<Eigen::Vector3d> points;
  std::string colour = "#1f77b4";
  char marker = 's';  // 's' square, '+' plus, 'o' circle
  bool line = false;  // join consecutive points
};
struct Scatter3d {
  std::string title;
  std::vector<std::string> axis_labels = {"g1", "g2", "g3"};
  std::vector<Scatter3dSeries> series;
  double azimuth_deg = 35, elevation_deg = 25;
  int width = 520, height = 440;
};
std::string Scatter3dSvg(const Scatter3d& chart);

// Escapes &, <, >, " for SVG / HTML text.
std::string XmlEscape(const std::string& s);

}  // namespace er
