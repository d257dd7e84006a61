// guff tune plot: the paper's figures 9 and 10 as one hand-written SVG: keyframe distances per
// segment (uniformity's input) and intermediate frames per segment for the three evolution curves
// combined with uniformity (plus uniformity alone for reference).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "tune_common.h"

namespace guff::cli::tune {
namespace {

constexpr CommandInfo kPlot{"plot",
                            "figure 9 (distances per segment) and figure 10 (frames per segment for the three curves)",
                            kTuneGroup};

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// A "nice" tick step (1, 2 or 5 times a power of ten) giving about `count` ticks over [0, top].
double nice_step(double top, int count) {
  if (!(top > 0.0)) return 1.0;
  const double raw = top / count;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw) return m * p;
  return 10.0 * p;
}

struct Series {
  std::string name, colour, dash;
  std::vector<double> values;
};

// One chart: x = segment index 0..n-1 (labelled by the keyframe the segment starts at), y from 0.
class Chart {
 public:
  Chart(double x, double y, double w, double h) : x_(x), y_(y), w_(w), h_(h) {}

  void draw(std::string& svg, const std::string& title, const std::string& y_label, const std::vector<Series>& series,
            bool bars, bool integer_ticks) {
    size_t n = 0;
    double top = 0.0;
    for (const auto& s : series) {
      n = std::max(n, s.values.size());
      for (double v : s.values)
        if (std::isfinite(v)) top = std::max(top, v);
    }
    double step = nice_step(top, 6);
    if (integer_ticks) step = std::max(1.0, std::round(step));
    top = std::max(step, std::ceil(top / step) * step);
    const auto px = [&](double i) { return x_ + (n <= 1 ? 0.5 * w_ : (i + 0.5) * w_ / static_cast<double>(n)); };
    const auto py = [&](double v) { return y_ + h_ - v / top * h_; };
    svg += "<text x=\"" + fmt(x_ + w_ / 2) + "\" y=\"" + fmt(y_ - 14) +
           "\" text-anchor=\"middle\" font-size=\"15\" font-weight=\"bold\">" + escape(title) + "</text>\n";
    // Grid and y ticks.
    for (double v = 0.0; v <= top + 1e-9 * top; v += step) {
      svg += "<line x1=\"" + fmt(x_) + "\" y1=\"" + fmt(py(v)) + "\" x2=\"" + fmt(x_ + w_) + "\" y2=\"" + fmt(py(v)) +
             "\" stroke=\"#ddd\"/>\n";
      svg += "<text x=\"" + fmt(x_ - 6) + "\" y=\"" + fmt(py(v) + 4) + "\" text-anchor=\"end\" font-size=\"11\">" +
             fmt(v) + "</text>\n";
    }
    // x ticks: about 12 labels.
    const size_t xstep = std::max<size_t>(1, static_cast<size_t>(nice_step(static_cast<double>(n), 12)));
    for (size_t i = 0; i < n; i += xstep) {
      svg += "<line x1=\"" + fmt(px(double(i))) + "\" y1=\"" + fmt(y_ + h_) + "\" x2=\"" + fmt(px(double(i))) +
             "\" y2=\"" + fmt(y_ + h_ + 5) + "\" stroke=\"#000\"/>\n";
      svg += "<text x=\"" + fmt(px(double(i))) + "\" y=\"" + fmt(y_ + h_ + 18) +
             "\" text-anchor=\"middle\" font-size=\"11\">" + std::to_string(i) + "</text>\n";
    }
    // Axes and labels.
    svg += "<line x1=\"" + fmt(x_) + "\" y1=\"" + fmt(y_ + h_) + "\" x2=\"" + fmt(x_ + w_) + "\" y2=\"" + fmt(y_ + h_) +
           "\" stroke=\"#000\"/>\n<line x1=\"" + fmt(x_) + "\" y1=\"" + fmt(y_) + "\" x2=\"" + fmt(x_) + "\" y2=\"" +
           fmt(y_ + h_) + "\" stroke=\"#000\"/>\n";
    svg += "<text x=\"" + fmt(x_ + w_ / 2) + "\" y=\"" + fmt(y_ + h_ + 36) +
           "\" text-anchor=\"middle\" font-size=\"12\">segment (keyframe k to k + 1)</text>\n";
    svg += "<text transform=\"translate(" + fmt(x_ - 48) + "," + fmt(y_ + h_ / 2) +
           ") rotate(-90)\" text-anchor=\"middle\" font-size=\"12\">" + escape(y_label) + "</text>\n";
    // Data.
    for (const auto& s : series) {
      if (bars) {
        const double bw = std::max(1.0, 0.7 * w_ / static_cast<double>(std::max<size_t>(n, 1)));
        for (size_t i = 0; i < s.values.size(); ++i)
          svg += "<rect x=\"" + fmt(px(double(i)) - bw / 2) + "\" y=\"" + fmt(py(s.values[i])) + "\" width=\"" +
                 fmt(bw) + "\" height=\"" + fmt(y_ + h_ - py(s.values[i])) + "\" fill=\"" + s.colour + "\"/>\n";
      } else {
        svg += "<polyline fill=\"none\" stroke=\"" + s.colour + "\" stroke-width=\"2\"" +
               (s.dash.empty() ? "" : " stroke-dasharray=\"" + s.dash + "\"") + " points=\"";
        for (size_t i = 0; i < s.values.size(); ++i) svg += fmt(px(double(i))) + "," + fmt(py(s.values[i])) + " ";
        svg += "\"/>\n";
      }
    }
    // Legend (top centre, inside the plot: slow in / slow out keeps the middle of fig. 10 low).
    const double lx = x_ + w_ / 2 - 91, ly = y_ + 8;
    svg += "<rect x=\"" + fmt(lx) + "\" y=\"" + fmt(ly) + "\" width=\"182\" height=\"" +
           fmt(10.0 + 18.0 * static_cast<double>(series.size())) +
           "\" fill=\"white\" fill-opacity=\"0.85\" stroke=\"#999\"/>\n";
    for (size_t k = 0; k < series.size(); ++k) {
      const double yy = ly + 16 + 18 * static_cast<double>(k);
      svg += "<line x1=\"" + fmt(lx + 8) + "\" y1=\"" + fmt(yy - 4) + "\" x2=\"" + fmt(lx + 36) + "\" y2=\"" +
             fmt(yy - 4) + "\" stroke=\"" + series[k].colour + "\" stroke-width=\"" + (bars ? "8" : "2") + "\"" +
             (series[k].dash.empty() ? "" : " stroke-dasharray=\"" + series[k].dash + "\"") + "/>\n";
      svg += "<text x=\"" + fmt(lx + 44) + "\" y=\"" + fmt(yy) + "\" font-size=\"12\">" + escape(series[k].name) +
             "</text>\n";
    }
  }

 private:
  double x_, y_, w_, h_;
};

struct PlotFlags {
  std::string mesh, anim, output;
  PlanArgs plan;
};

int plot(const PlotFlags& o) {
  PlanFlags flags;
  if (!read_plan_flags("plot", o.plan, true, tuning::Curve::kCubic, flags)) return 1;
  Analysed a;
  if (!load_analysed("plot", o.mesh, o.anim, nullptr, false, a)) return 1;
  const tuning::PlanRequest request = request_for(flags, a.clip->num_frames() - 1);
  const tuning::SegmentTable t =
      tuning::analyze_segments(a.distances, request, flags.timing, a.clip->frame_rate(), flags.fps_ref);
  Series dist{"distance", "#4a7ab5", "", {}}, unif{"uniformity only", "#888", "6,4", {}},
      sine{"sine", "#d62728", "", {}}, parab{"parabola", "#2ca02c", "", {}}, cubic{"cubic", "#1f3fbf", "", {}};
  for (const auto& r : t.rows) {
    dist.values.push_back(r.distance);
    unif.values.push_back(r.uniformity);
    sine.values.push_back(r.sine);
    parab.values.push_back(r.parabola);
    cubic.values.push_back(r.cubic);
  }
  const double W = 960, H = 800;
  std::string svg = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" +
                    fmt(W) + "\" height=\"" + fmt(H) + "\" viewBox=\"0 0 " + fmt(W) + " " + fmt(H) +
                    "\" font-family=\"sans-serif\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  const std::string name = std::filesystem::path(a.anim_path).filename().string();
  svg += "<text x=\"" + fmt(W / 2) + "\" y=\"26\" text-anchor=\"middle\" font-size=\"18\">" +
         escape("guff tune: " + name + " (" + std::to_string(a.clip->num_frames()) + " keyframes, " +
                std::to_string(t.total) + " intermediate frames)") +
         "</text>\n";
  Chart(90, 70, 830, 270)
      .draw(svg, "Fig. 9: keyframe distance per segment (sum of vertex distances, eq. 1)", "distance (model units)",
            {dist}, true, false);
  Chart(90, 440, 830, 290)
      .draw(svg, "Fig. 10: intermediate frames per segment, uniformity and evolution combined", "intermediate frames",
            {unif, sine, parab, cubic}, false, true);
  svg += "</svg>\n";
  const std::string& output = o.output;
  if (!write_file("guff tune plot", output, svg)) return 1;
  std::printf("%s\n", output.c_str());
  return 0;
}

}  // namespace

void add_plot(CLI::App& tune, Command& chosen) {
  auto o = std::make_shared<PlotFlags>();
  CLI::App* cmd = add_command(tune, kPlot, chosen, o, plot);
  add_mesh_and_anim(*cmd, o->mesh, o->anim);
  add_output(*cmd, o->output, "the SVG to write", "PLOT.svg");
  add_plan_flags(*cmd, o->plan);
}

}  // namespace guff::cli::tune
