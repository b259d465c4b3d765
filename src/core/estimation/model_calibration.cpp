#include "ardrone_nav/core/estimation/model_calibration.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace ardrone_nav {
namespace core {
namespace estimation {

namespace {

// ----- validation helpers ---------------------------------------------------------------------------------------

class Problems {
 public:
  void check(bool ok, const char* what) {
    if (!ok) text_ += std::string(text_.empty() ? "" : "\n") + what;
  }
  std::string text() const { return text_; }

 private:
  std::string text_;
};

bool finiteIn(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

std::string format(const char* fmt, double a) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), fmt, a);
  return buf;
}

// ----- the recording on a uniform grid --------------------------------------------------------------------------

// One continuous piece of usable flight, resampled on the grid t0 + i * step. Raw signals are linearly
// interpolated between packets (the sonar altitude between its readings, not its held values); yaw is unwrapped;
// the velocity is rotated into the world frame by the navdata yaw.
struct Segment {
  double t0 = 0.0;
  std::vector<double> roll, pitch, yaw, vx, vy, vz, z;
  std::vector<unsigned char> vision;
  std::size_t packets = 0;
  int size() const { return static_cast<int>(roll.size()); }
};

struct Prepared {
  std::string error;
  std::vector<Segment> segments;
  std::size_t packets = 0;  // navdata in the segments
  double flight_time = 0.0;
};

bool finiteNavdata(const NavdataMeasurement& m) {
  return std::isfinite(m.stamp) && std::isfinite(m.roll) && std::isfinite(m.pitch) && std::isfinite(m.yaw) &&
         std::isfinite(m.vx) && std::isfinite(m.vy) && std::isfinite(m.vz) && std::isfinite(m.altitude);
}

Segment resample(const std::vector<NavdataMeasurement>& run, double step) {
  Segment s;
  s.packets = run.size();
  const std::size_t k_count = run.size();
  std::vector<double> yaw(k_count);
  yaw[0] = run[0].yaw;
  for (std::size_t k = 1; k < k_count; ++k) yaw[k] = yaw[k - 1] + wrapAngle(run[k].yaw - run[k - 1].yaw);
  // Sonar readings: the packets where the held value changes (the first packet of a run counts as one).
  std::vector<std::size_t> knots{0};
  for (std::size_t k = 1; k < k_count; ++k) {
    if (run[k].altitude != run[k - 1].altitude) knots.push_back(k);
  }
  const double t0 = run.front().stamp;
  const int n = static_cast<int>(std::floor((run.back().stamp - t0) / step + 1e-9)) + 1;
  s.t0 = t0;
  for (auto* v : {&s.roll, &s.pitch, &s.yaw, &s.vx, &s.vy, &s.vz, &s.z}) v->resize(n);
  s.vision.resize(n);
  std::size_t k = 0, q = 0;
  for (int i = 0; i < n; ++i) {
    const double t = t0 + i * step;
    while (k + 2 < k_count && run[k + 1].stamp <= t) ++k;
    const NavdataMeasurement& a = run[k];
    const NavdataMeasurement& b = run[std::min(k + 1, k_count - 1)];
    const double span = b.stamp - a.stamp;
    const double w = span > 0.0 ? std::clamp((t - a.stamp) / span, 0.0, 1.0) : 0.0;
    auto lerp = [w](double x, double y) { return x + w * (y - x); };
    s.roll[i] = lerp(a.roll, b.roll);
    s.pitch[i] = lerp(a.pitch, b.pitch);
    const double psi = lerp(yaw[k], yaw[std::min(k + 1, k_count - 1)]);
    s.yaw[i] = psi;
    const double hx = lerp(a.vx, b.vx), hy = lerp(a.vy, b.vy);
    const double c = std::cos(psi), sn = std::sin(psi);
    s.vx[i] = c * hx - sn * hy;  // world = Rz(yaw) heading frame (filter_model.h navdataObservation inverted)
    s.vy[i] = sn * hx + c * hy;
    s.vz[i] = lerp(a.vz, b.vz);
    s.vision[i] = a.velocity_from_vision && b.velocity_from_vision;
    while (q + 1 < knots.size() && run[knots[q + 1]].stamp <= t) ++q;
    if (q + 1 < knots.size()) {
      const NavdataMeasurement& za = run[knots[q]];
      const NavdataMeasurement& zb = run[knots[q + 1]];
      const double zs = zb.stamp - za.stamp;
      const double zw = zs > 0.0 ? std::clamp((t - za.stamp) / zs, 0.0, 1.0) : 0.0;
      s.z[i] = za.altitude + zw * (zb.altitude - za.altitude);
    } else {
      s.z[i] = run[knots[q]].altitude;  // after the last reading: held
    }
  }
  return s;
}

// Splits the recording's navdata into runs of continuous flight and resamples each that lasts min_duration.
Prepared prepare(const FlightRecording& rec, const RecordingOptions& o, double min_duration) {
  Prepared p;
  if (rec.navdata.empty()) {
    p.error = "the recording has no navdata";
    return p;
  }
  std::vector<RecordedNavdata> nav;
  nav.reserve(rec.navdata.size());
  for (const RecordedNavdata& r : rec.navdata) {
    if (finiteNavdata(r.m)) nav.push_back(r);
  }
  std::stable_sort(nav.begin(), nav.end(),
                   [](const RecordedNavdata& a, const RecordedNavdata& b) { return a.m.stamp < b.m.stamp; });
  std::size_t flying = 0;
  std::vector<NavdataMeasurement> run;
  double last_reading = std::numeric_limits<double>::quiet_NaN();
  auto close = [&]() {
    if (run.size() >= 2 && run.back().stamp - run.front().stamp >= min_duration) {
      p.segments.push_back(resample(run, o.grid_step));
      p.packets += run.size();
      p.flight_time += run.back().stamp - run.front().stamp;
    }
    run.clear();
  };
  for (const RecordedNavdata& r : nav) {
    if (!r.flying) {
      close();
      continue;
    }
    ++flying;
    const NavdataMeasurement& m = r.m;
    if (!run.empty()) {
      const NavdataMeasurement& prev = run.back();
      if (m.stamp <= prev.stamp) continue;  // a duplicate stamp: keep the first
      const bool gap = m.stamp - prev.stamp > o.max_navdata_gap;
      const bool yaw_jump = std::fabs(wrapAngle(m.yaw - prev.yaw)) > o.yaw_jump;
      const bool altitude_jump = m.altitude != prev.altitude && std::fabs(m.altitude - last_reading) > o.altitude_jump;
      if (gap || yaw_jump || altitude_jump) close();
    }
    if (run.empty() || m.altitude != run.back().altitude) last_reading = m.altitude;
    run.push_back(m);
  }
  close();
  if (flying == 0) {
    p.error = "the recording has no navdata in flight (state flying, hovering or go-to-fix-point): " +
              std::to_string(rec.navdata.size()) + " packets on the ground, taking off or landing";
  } else if (p.segments.empty()) {
    p.error = format("too few samples: no piece of continuous flight lasts %.2f s", min_duration) +
              " (navdata gaps > " + format("%.3f s", o.max_navdata_gap) + ", yaw or sonar jumps split it)";
  }
  return p;
}

// ----- commands on the grid -------------------------------------------------------------------------------------

// The commands as the drone received them: piecewise constant, each acting from its stamp + delay until the next
// one, or for command_hold, after which (as before the first, and for an all-zero cmd_vel) the firmware hovers.
// Sampling that signal at grid points would move every switch to the next grid point (a bias of half a step in
// the delay); integrating it exactly over each grid cell keeps where in the cell it switched.
struct CommandGrid {
  std::vector<ControlInput> u;       // mean over the cell [t_i - step/2, t_i + step/2] (the fit's samples)
  std::vector<unsigned char> hover;  // the firmware hovered during some of that cell
  std::vector<ControlInput> step_u;  // mean over [t_i, t_i+1] (the score's model steps)
};

std::vector<CommandSample> cleanCommands(const std::vector<CommandSample>& in) {
  std::vector<CommandSample> out;
  out.reserve(in.size());
  for (const CommandSample& c : in) {
    const ControlInput& u = c.u;
    if (!std::isfinite(c.stamp) || !std::isfinite(u.linear_x) || !std::isfinite(u.linear_y) ||
        !std::isfinite(u.linear_z) || !std::isfinite(u.angular_z)) {
      continue;  // the driver hovers on a non-finite cmd_vel
    }
    CommandSample k = c;
    // The driver clamps each field to [-1, 1] before it becomes a PCMD.
    k.u.linear_x = std::clamp(u.linear_x, -1.0, 1.0);
    k.u.linear_y = std::clamp(u.linear_y, -1.0, 1.0);
    k.u.linear_z = std::clamp(u.linear_z, -1.0, 1.0);
    k.u.angular_z = std::clamp(u.angular_z, -1.0, 1.0);
    out.push_back(k);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const CommandSample& a, const CommandSample& b) { return a.stamp < b.stamp; });
  return out;
}

bool isZero(const ControlInput& u) {
  return std::fabs(u.linear_x) < 1e-6 && std::fabs(u.linear_y) < 1e-6 && std::fabs(u.linear_z) < 1e-6 &&
         std::fabs(u.angular_z) < 1e-6;
}

// The integral of the acting command (and of the hover indicator) from the start to increasing times.
class CommandIntegrator {
 public:
  struct Value {
    double x = 0, y = 0, z = 0, yaw = 0, hover = 0;
  };

  CommandIntegrator(const std::vector<CommandSample>& cmds, double delay, double hold, double start)
      : cmds_(cmds), delay_(delay), hold_(hold), t_(start) {
    // The last command acting at `start`.
    next_ = static_cast<std::size_t>(
        std::upper_bound(cmds_.begin(), cmds_.end(), start - delay_ + 1e-9,
                         [](double t, const CommandSample& c) { return t < c.stamp; }) -
        cmds_.begin());
  }

  /// The integral from `start` to t (t non-decreasing).
  const Value& to(double t) {
    while (t_ < t) {
      // The piece [t_, end) during which the acting command does not change.
      double end = t;
      if (next_ < cmds_.size()) end = std::min(end, cmds_[next_].stamp + delay_);
      bool hover = true;
      ControlInput u;
      if (next_ > 0) {
        const CommandSample& c = cmds_[next_ - 1];
        const double expiry = c.stamp + delay_ + hold_;
        if (t_ < expiry - 1e-12) {
          end = std::min(end, expiry);
          u = c.u;
          hover = isZero(u);
        }
      }
      const double dt = end - t_;
      if (!hover) {
        sum_.x += dt * u.linear_x;
        sum_.y += dt * u.linear_y;
        sum_.z += dt * u.linear_z;
        sum_.yaw += dt * u.angular_z;
      } else {
        sum_.hover += dt;
      }
      t_ = end;
      // Commands stamped within 1 ns of a boundary count as acting from it (stamps and grids in floating point).
      while (next_ < cmds_.size() && cmds_[next_].stamp + delay_ <= t_ + 1e-9) ++next_;
    }
    return sum_;
  }

 private:
  const std::vector<CommandSample>& cmds_;
  double delay_, hold_, t_;
  std::size_t next_ = 0;
  Value sum_;
};

ControlInput meanOver(const CommandIntegrator::Value& a, const CommandIntegrator::Value& b, double dt) {
  ControlInput u;
  u.linear_x = (b.x - a.x) / dt;
  u.linear_y = (b.y - a.y) / dt;
  u.linear_z = (b.z - a.z) / dt;
  u.angular_z = (b.yaw - a.yaw) / dt;
  return u;
}

CommandGrid commandGrid(const Segment& s, const std::vector<CommandSample>& cmds, double step, double delay,
                        double hold) {
  CommandGrid g;
  const int n = s.size();
  g.u.resize(n);
  g.hover.resize(n);
  g.step_u.resize(n);
  {
    CommandIntegrator in(cmds, delay, hold, s.t0 - 0.5 * step);
    CommandIntegrator::Value prev = in.to(s.t0 - 0.5 * step);
    for (int i = 0; i < n; ++i) {
      const CommandIntegrator::Value next = in.to(s.t0 + (i + 0.5) * step);
      g.u[i] = meanOver(prev, next, step);
      g.hover[i] = next.hover - prev.hover > 1e-9 * step;
      prev = next;
    }
  }
  CommandIntegrator in(cmds, delay, hold, s.t0);
  CommandIntegrator::Value prev = in.to(s.t0);
  for (int i = 0; i + 1 < n; ++i) {
    const CommandIntegrator::Value next = in.to(s.t0 + (i + 1) * step);
    g.step_u[i] = meanOver(prev, next, step);
    prev = next;
  }
  return g;
}

// ----- smoothing and integrals ----------------------------------------------------------------------------------

// Moving average over 2k+1 samples (shrinking at the ends, which the margins keep out of every window).
std::vector<double> boxSmooth(const std::vector<double>& x, int k) {
  const int n = static_cast<int>(x.size());
  std::vector<double> prefix(n + 1, 0.0), out(n);
  for (int i = 0; i < n; ++i) prefix[i + 1] = prefix[i] + x[i];
  for (int i = 0; i < n; ++i) {
    const int a = std::max(0, i - k), b = std::min(n - 1, i + k);
    out[i] = (prefix[b + 1] - prefix[a]) / (b - a + 1);
  }
  return out;
}

std::vector<double> smooth(const std::vector<double>& x, int k) { return boxSmooth(boxSmooth(x, k), k); }

// P[i] = integral of x from sample 0 to sample i (trapezoid).
std::vector<double> integral(const std::vector<double>& x, double step) {
  std::vector<double> p(x.size(), 0.0);
  for (std::size_t i = 1; i < x.size(); ++i) p[i] = p[i - 1] + 0.5 * step * (x[i - 1] + x[i]);
  return p;
}

// The derivative of a smooth signal (central differences; one-sided at the ends).
std::vector<double> derivative(const std::vector<double>& x, double step) {
  const int n = static_cast<int>(x.size());
  std::vector<double> d(n, 0.0);
  if (n < 2) return d;
  for (int i = 1; i + 1 < n; ++i) d[i] = (x[i + 1] - x[i - 1]) / (2.0 * step);
  d[0] = (x[1] - x[0]) / step;
  d[n - 1] = (x[n - 1] - x[n - 2]) / step;
  return d;
}

// C[i] = number of flagged samples before sample i.
std::vector<int> countPrefix(const std::vector<unsigned char>& flag) {
  std::vector<int> c(flag.size() + 1, 0);
  for (std::size_t i = 0; i < flag.size(); ++i) c[i + 1] = c[i] + (flag[i] ? 1 : 0);
  return c;
}

bool noneIn(const std::vector<int>& prefix, int a, int b) { return prefix[b + 1] - prefix[a] == 0; }

int smoothingHalfWidth(const RecordingOptions& o) {
  return std::max(0, static_cast<int>(std::lround(o.smoothing_width / (2.0 * o.grid_step))));
}

// The vertical pair's smoothing (wider when its speed comes from the sonar).
int verticalHalfWidth(const RecordingOptions& o) {
  if (o.vertical_source != VerticalSpeedSource::Altitude) return smoothingHalfWidth(o);
  return std::max(0, static_cast<int>(std::lround(o.vertical_smoothing_width / (2.0 * o.grid_step))));
}

// Samples a window needs on either side for its smoothed signals.
int marginOf(const RecordingOptions& o) { return 2 * std::max(smoothingHalfWidth(o), verticalHalfWidth(o)) + 1; }

// ----- the delay-independent signals of a segment ---------------------------------------------------------------

struct Signals {
  int n = 0;
  // Smoothed.
  std::vector<double> roll, pitch, yaw, vx, vy, vz_nav, z;
  // Integrals of smoothed signals.
  std::vector<double> i_roll, i_pitch, i_vx, i_vy, i_vz_nav, i_r13, i_r23, i_yaw, i_z;
  std::vector<int> no_vision;  // prefix counts
  std::vector<unsigned char> tilted;  // the thrust tilts more than the excitation threshold (raw)
};

Signals signalsOf(const Segment& s, const RecordingOptions& o, double tilt_excitation) {
  Signals g;
  g.n = s.size();
  const int k = smoothingHalfWidth(o);
  const double h = o.grid_step;
  std::vector<double> r13(g.n), r23(g.n);
  g.tilted.resize(g.n);
  for (int i = 0; i < g.n; ++i) {
    const ThrustDirection d = thrustDirection(s.roll[i], s.pitch[i], s.yaw[i]);
    r13[i] = d.r13;
    r23[i] = d.r23;
    g.tilted[i] = std::hypot(d.r13, d.r23) > std::sin(tilt_excitation);
  }
  g.roll = smooth(s.roll, k);
  g.pitch = smooth(s.pitch, k);
  g.yaw = smooth(s.yaw, k);
  g.vx = smooth(s.vx, k);
  g.vy = smooth(s.vy, k);
  g.vz_nav = smooth(s.vz, k);
  g.z = smooth(s.z, verticalHalfWidth(o));
  g.i_roll = integral(g.roll, h);
  g.i_pitch = integral(g.pitch, h);
  g.i_vx = integral(g.vx, h);
  g.i_vy = integral(g.vy, h);
  g.i_vz_nav = integral(g.vz_nav, h);
  g.i_yaw = integral(g.yaw, h);
  g.i_z = integral(g.z, h);
  g.i_r13 = integral(smooth(r13, k), h);
  g.i_r23 = integral(smooth(r23, k), h);
  std::vector<unsigned char> no_vision(g.n);
  for (int i = 0; i < g.n; ++i) no_vision[i] = !s.vision[i];
  g.no_vision = countPrefix(no_vision);
  return g;
}

// The command regressors of a segment at one delay (smoothed and integrated).
struct CommandSignals {
  std::vector<double> i_roll_cmd, i_pitch_cmd, i_yaw_cmd, i_gaz, ii_yaw_cmd, ii_gaz;
  std::vector<int> hover;  // prefix counts
  std::vector<unsigned char> tilt_cmd, yaw_cmd, gaz_cmd;  // excited samples (raw command)
};

CommandSignals commandSignalsOf(const CommandGrid& cg, const RecordingOptions& o, const ModelConstants& base,
                                double excitation) {
  CommandSignals c;
  const int n = static_cast<int>(cg.u.size());
  const int k = smoothingHalfWidth(o);
  const double h = o.grid_step;
  const double clamp = base.tilt_command_clamp;
  std::vector<double> sr(n), sp(n), sy(n), sg(n);
  c.tilt_cmd.resize(n);
  c.yaw_cmd.resize(n);
  c.gaz_cmd.resize(n);
  for (int i = 0; i < n; ++i) {
    const ControlInput& u = cg.u[i];
    // The model's targets divided by their gains (filter_model.cpp controlTargets()).
    sr[i] = -std::clamp(u.linear_y, -clamp, clamp);
    sp[i] = std::clamp(u.linear_x, -clamp, clamp);
    sy[i] = u.angular_z;
    sg[i] = u.linear_z * (u.linear_z < 0.0 ? base.descent_factor : 1.0);
    c.tilt_cmd[i] = !cg.hover[i] && std::max(std::fabs(u.linear_x), std::fabs(u.linear_y)) > excitation;
    c.yaw_cmd[i] = std::fabs(u.angular_z) > excitation;
    c.gaz_cmd[i] = std::fabs(u.linear_z) > excitation;
  }
  c.i_roll_cmd = integral(smooth(sr, k), h);
  c.i_pitch_cmd = integral(smooth(sp, k), h);
  c.i_yaw_cmd = integral(smooth(sy, k), h);
  c.i_gaz = integral(smooth(sg, verticalHalfWidth(o)), h);
  c.ii_yaw_cmd = integral(c.i_yaw_cmd, h);
  c.ii_gaz = integral(c.i_gaz, h);
  c.hover = countPrefix(cg.hover);
  return c;
}

// ----- least squares per pair -----------------------------------------------------------------------------------

// Rows of  y = A x1 + B x2  (x2 carries the minus sign of the decay).
struct Rows {
  std::vector<double> y, x1, x2;
  std::size_t windows = 0;
  std::size_t excited = 0;  // grid samples
  void add(double yy, double a, double b) {
    y.push_back(yy);
    x1.push_back(a);
    x2.push_back(b);
  }
};

struct LinearFit {
  bool solved = false;
  double a = 0.0, b = 0.0;
  double residual_rms = 0.0, relative_residual = 1.0, correlation = 0.0;
};

LinearFit solve(const Rows& r) {
  LinearFit f;
  double s11 = 0, s12 = 0, s22 = 0, s1y = 0, s2y = 0, syy = 0;
  for (std::size_t i = 0; i < r.y.size(); ++i) {
    s11 += r.x1[i] * r.x1[i];
    s12 += r.x1[i] * r.x2[i];
    s22 += r.x2[i] * r.x2[i];
    s1y += r.x1[i] * r.y[i];
    s2y += r.x2[i] * r.y[i];
    syy += r.y[i] * r.y[i];
  }
  if (!(s11 > 0.0) || !(s22 > 0.0) || !(syy > 0.0)) return f;
  f.correlation = s12 / std::sqrt(s11 * s22);
  const double det = s11 * s22 - s12 * s12;
  if (!(det > 1e-12 * s11 * s22)) return f;
  f.a = (s22 * s1y - s12 * s2y) / det;
  f.b = (s11 * s2y - s12 * s1y) / det;
  double ss = 0.0;
  for (std::size_t i = 0; i < r.y.size(); ++i) {
    const double e = r.y[i] - f.a * r.x1[i] - f.b * r.x2[i];
    ss += e * e;
  }
  f.residual_rms = std::sqrt(ss / static_cast<double>(r.y.size()));
  f.relative_residual = ss / syy;
  f.solved = std::isfinite(f.a) && std::isfinite(f.b);
  return f;
}

struct Windows {
  int horizontal = 0, attitude = 0, yaw = 0, vertical = 0, stride = 1, margin = 0;
};

Windows windowsOf(const CalibrationOptions& o) {
  const double h = o.recording.grid_step;
  auto len = [h](double s) { return std::max(1, static_cast<int>(std::lround(s / h))); };
  Windows w;
  w.horizontal = len(o.window_horizontal);
  w.attitude = len(o.window_attitude);
  w.yaw = len(o.window_yaw);
  w.vertical = len(o.window_vertical);
  w.stride = len(o.window_stride);
  w.margin = marginOf(o.recording);
  return w;
}

// Every window of length L samples (and its smoothing margin) inside [0, n), stepping by the stride.
template <typename F>
void forEachWindow(int n, int L, const Windows& w, F f) {
  for (int i0 = w.margin; i0 + L + w.margin <= n - 1; i0 += w.stride) f(i0, i0 + L, i0 - w.margin, i0 + L + w.margin);
}

void horizontalRows(const Signals& g, const Windows& w, Rows& rows) {
  for (int i = w.margin; i < g.n - w.margin; ++i) {
    if (g.tilted[i] && noneIn(g.no_vision, i, i)) ++rows.excited;
  }
  forEachWindow(g.n, w.horizontal, w, [&](int i0, int i1, int a, int b) {
    if (!noneIn(g.no_vision, a, b)) return;
    ++rows.windows;
    rows.add(g.vx[i1] - g.vx[i0], g.i_r13[i1] - g.i_r13[i0], -(g.i_vx[i1] - g.i_vx[i0]));
    rows.add(g.vy[i1] - g.vy[i0], g.i_r23[i1] - g.i_r23[i0], -(g.i_vy[i1] - g.i_vy[i0]));
  });
}

void attitudeRows(const Signals& g, const CommandSignals& c, const Windows& w, Rows& rows) {
  for (int i = w.margin; i < g.n - w.margin; ++i) rows.excited += c.tilt_cmd[i] ? 1 : 0;
  forEachWindow(g.n, w.attitude, w, [&](int i0, int i1, int a, int b) {
    if (!noneIn(c.hover, a, b)) return;  // the firmware's hover sets the tilt, not the command
    ++rows.windows;
    rows.add(g.roll[i1] - g.roll[i0], c.i_roll_cmd[i1] - c.i_roll_cmd[i0], -(g.i_roll[i1] - g.i_roll[i0]));
    rows.add(g.pitch[i1] - g.pitch[i0], c.i_pitch_cmd[i1] - c.i_pitch_cmd[i0], -(g.i_pitch[i1] - g.i_pitch[i0]));
  });
}

// The second difference f(a) - 2 f(m) + f(b) over a hat's support [a, b] with apex m.
double secondDifference(const std::vector<double>& f, int a, int m, int b) { return f[a] - 2.0 * f[m] + f[b]; }

// The second-order responses (yaw rate from yaw, climb rate from altitude):  p'' = A s - B p'.  Multiplied by a
// hat test function (0 at both ends of the window, apex in the middle) and integrated by parts, it holds with no
// derivative of p at all and no initial condition:
//   p(a) - 2 p(m) + p(b) = A [SS(a) - 2 SS(m) + SS(b)] - B [P(a) - 2 P(m) + P(b)]
// with P the integral of p and SS the double integral of s. The noise of p is in the left-hand side (harmless)
// and, averaged, in the B regressor (errors in variables: the longer the window, the smaller; see the header).
template <typename Mask>
void hatRows(int n, int L, const Windows& w, const std::vector<double>& p, const std::vector<double>& P,
             const std::vector<double>& SS, Mask valid, Rows& rows) {
  const int half = std::max(1, L / 2);
  forEachWindow(n, 2 * half, w, [&](int i0, int i2, int a, int b) {
    if (!valid(a, b)) return;
    const int m = i0 + half;
    ++rows.windows;
    rows.add(secondDifference(p, i0, m, i2), secondDifference(SS, i0, m, i2), -secondDifference(P, i0, m, i2));
  });
}

void yawRows(const Signals& g, const CommandSignals& c, const Windows& w, Rows& rows) {
  for (int i = w.margin; i < g.n - w.margin; ++i) rows.excited += c.yaw_cmd[i] ? 1 : 0;
  hatRows(g.n, w.yaw, w, g.yaw, g.i_yaw, c.ii_yaw_cmd, [](int, int) { return true; }, rows);
}

void verticalRows(const Signals& g, const CommandSignals& c, const Windows& w, VerticalSpeedSource source,
                  Rows& rows) {
  for (int i = w.margin; i < g.n - w.margin; ++i) rows.excited += c.gaz_cmd[i] ? 1 : 0;
  if (source == VerticalSpeedSource::Altitude) {
    hatRows(g.n, w.vertical, w, g.z, g.i_z, c.ii_gaz, [](int, int) { return true; }, rows);
    return;
  }
  forEachWindow(g.n, w.vertical, w, [&](int i0, int i1, int, int) {
    ++rows.windows;
    rows.add(g.vz_nav[i1] - g.vz_nav[i0], c.i_gaz[i1] - c.i_gaz[i0], -(g.i_vz_nav[i1] - g.i_vz_nav[i0]));
  });
}

struct PairText {
  const char* name;
  const char* excitation;  // what counts as excitation
  const char* advice;      // what to fly
  double gain_factor;      // A = rate * gain * gain_factor
};

PairText pairText(ModelPair p) {
  switch (p) {
    case ModelPair::Horizontal:
      return {"horizontal (c1, c2)", "tilt above the tilt threshold with bottom-camera vision",
              "fly forward/backward and left/right: linear.x and linear.y steps of +-0.3..0.5 for 1-2 s, each "
              "followed by the opposite step to brake, over a textured floor",
              1.0};
    case ModelPair::Attitude:
      return {"attitude (c3, c4)", "tilt commands (|linear.x| or |linear.y| above the threshold, not hovering)",
              "fly linear.x and linear.y steps of +-0.3..0.5 for 0.5-1 s, both signs", kDegToRad};
    case ModelPair::Yaw:
      return {"yaw (c5, c6)", "yaw commands (|angular.z| above the threshold)",
              "turn: angular.z steps of +-0.5..1 for 1-2 s, both ways", kDegToRad};
    case ModelPair::Vertical:
    default:
      return {"vertical (c7, c8)", "gaz commands (|linear.z| above the threshold)",
              "climb and descend: linear.z steps of +-0.5..1 for 1 s, between 0.5 m and 2 m", 1.0};
  }
}

// Fits one pair from its rows and checks the result.
PairFit finishPair(ModelPair p, const Rows& rows, const CalibrationOptions& o, double flight_time) {
  const PairText text = pairText(p);
  PairFit f;
  f.windows = rows.windows;
  f.excited_samples = rows.excited;
  f.excited_time = static_cast<double>(rows.excited) * o.recording.grid_step;
  const LinearFit lf = solve(rows);
  f.regressor_correlation = lf.correlation;
  f.residual_rms = lf.residual_rms;
  f.relative_residual = lf.relative_residual;
  if (lf.solved && lf.b > 0.0) {
    f.rate = lf.b;
    f.gain = lf.a / (lf.b * text.gain_factor);
  }
  char buf[512];
  if (f.excited_time < o.min_excited_time) {
    std::snprintf(buf, sizeof(buf),
                  "%s: not excited enough: %.2f s of %s in %.1f s of usable flight, at least %.1f s needed; %s",
                  text.name, f.excited_time, text.excitation, flight_time, o.min_excited_time, text.advice);
  } else if (rows.windows < 10) {
    std::snprintf(buf, sizeof(buf), "%s: too few samples: %zu windows of usable flight; %s", text.name,
                  rows.windows, text.advice);
  } else if (!lf.solved || std::fabs(lf.correlation) > o.max_regressor_correlation) {
    std::snprintf(buf, sizeof(buf),
                  "%s: the response rate and the gain cannot be told apart (regressor correlation %.4f): the "
                  "commands held still; %s",
                  text.name, lf.correlation, text.advice);
  } else {
    ModelConstants c = o.base;
    double* rate = nullptr;
    double* gain = nullptr;
    switch (p) {
      case ModelPair::Horizontal: rate = &c.c1; gain = &c.c2; break;
      case ModelPair::Attitude: rate = &c.c3; gain = &c.c4; break;
      case ModelPair::Yaw: rate = &c.c5; gain = &c.c6; break;
      case ModelPair::Vertical: rate = &c.c7; gain = &c.c8; break;
    }
    *rate = lf.b;
    *gain = lf.b > 0.0 ? lf.a / (lf.b * text.gain_factor) : std::numeric_limits<double>::quiet_NaN();
    const std::string why = c.invalidReason();
    if (!why.empty()) {
      std::snprintf(buf, sizeof(buf), "%s: the fit is not physical (rate %.4g, gain %.4g): %s; %s", text.name,
                    lf.b, *gain, why.c_str(), text.advice);
    } else {
      f.fitted = true;
      f.rate = *rate;
      f.gain = *gain;
      return f;
    }
  }
  f.problem = buf;
  return f;
}

struct CommandPairRows {
  Rows attitude, yaw, vertical;
};

CommandPairRows commandRows(const Prepared& p, const std::vector<Signals>& sig, const std::vector<CommandSample>& cmds,
                            const CalibrationOptions& o, const Windows& w, double delay) {
  CommandPairRows r;
  for (std::size_t s = 0; s < p.segments.size(); ++s) {
    const CommandGrid cg =
        commandGrid(p.segments[s], cmds, o.recording.grid_step, delay, o.recording.command_hold);
    const CommandSignals c = commandSignalsOf(cg, o.recording, o.base, o.command_excitation);
    attitudeRows(sig[s], c, w, r.attitude);
    yawRows(sig[s], c, w, r.yaw);
    verticalRows(sig[s], c, w, o.recording.vertical_source, r.vertical);
  }
  return r;
}

}  // namespace

// ----- public ---------------------------------------------------------------------------------------------------

std::string RecordingOptions::validate() const {
  Problems p;
  p.check(finiteIn(grid_step, 1e-4, 0.05), "recording.grid_step must be in [0.0001, 0.05] s");
  p.check(finiteIn(smoothing_width, 0.0, 1.0), "recording.smoothing_width must be in [0, 1] s");
  p.check(finiteIn(vertical_smoothing_width, 0.0, 1.0), "recording.vertical_smoothing_width must be in [0, 1] s");
  p.check(finiteIn(command_hold, 0.0, 3600.0), "recording.command_hold must be in [0, 3600] s");
  p.check(finiteIn(max_navdata_gap, 1e-3, 10.0), "recording.max_navdata_gap must be in [0.001, 10] s");
  p.check(finiteIn(altitude_jump, 1e-3, 100.0), "recording.altitude_jump must be in [0.001, 100] m");
  p.check(finiteIn(yaw_jump, 1e-3, kPiValue), "recording.yaw_jump must be in [0.001, pi] rad");
  if (std::isfinite(grid_step) && std::isfinite(max_navdata_gap)) {
    p.check(max_navdata_gap >= grid_step, "recording.max_navdata_gap must be at least grid_step");
  }
  return p.text();
}

std::string CalibrationOptions::validate() const {
  Problems p;
  const std::string rec = recording.validate();
  p.check(rec.empty(), rec.c_str());
  const char* base_problem = base.invalidReason();
  p.check(*base_problem == '\0', (std::string("base: ") + base_problem).c_str());
  for (double w : {window_horizontal, window_attitude, window_yaw, window_vertical}) {
    p.check(finiteIn(w, 0.01, 30.0), "every window must be in [0.01, 30] s");
  }
  p.check(finiteIn(window_stride, 1e-4, 30.0), "window_stride must be in [0.0001, 30] s");
  p.check(finiteIn(control_delay, 0.0, 1.0), "control_delay must be in [0, 1] s");
  p.check(finiteIn(delay_min, 0.0, 1.0) && finiteIn(delay_max, 0.0, 1.0) && delay_min <= delay_max,
          "delay_min <= delay_max, both in [0, 1] s");
  p.check(finiteIn(delay_step, 1e-4, 1.0), "delay_step must be in [0.0001, 1] s");
  p.check(finiteIn(command_excitation, 0.0, 1.0), "command_excitation must be in [0, 1]");
  p.check(finiteIn(tilt_excitation, 0.0, 1.0), "tilt_excitation must be in [0, 1] rad");
  p.check(finiteIn(min_excited_time, 0.0, 3600.0), "min_excited_time must be in [0, 3600] s");
  p.check(finiteIn(max_regressor_correlation, 0.0, 1.0), "max_regressor_correlation must be in [0, 1]");
  return p.text();
}

std::string PredictionScoreOptions::validate() const {
  Problems p;
  const std::string rec = recording.validate();
  p.check(rec.empty(), rec.c_str());
  p.check(finiteIn(horizon, 0.01, 30.0), "horizon must be in [0.01, 30] s");
  p.check(finiteIn(start_interval, 1e-3, 30.0), "start_interval must be in [0.001, 30] s");
  p.check(finiteIn(control_delay, 0.0, 1.0), "control_delay must be in [0, 1] s");
  p.check(finiteIn(max_step, 1e-4, 0.1), "max_step must be in [0.0001, 0.1] s");
  for (double s : {attitude_scale, yaw_scale, velocity_scale, position_scale, altitude_scale}) {
    p.check(std::isfinite(s) && s > 0.0, "every scale must be positive");
  }
  return p.text();
}

const char* modelPairName(ModelPair pair) { return pairText(pair).name; }

bool CalibrationResult::ok() const {
  if (!error.empty()) return false;
  for (const PairFit& p : pairs) {
    if (!p.fitted) return false;
  }
  return true;
}

std::string CalibrationResult::problems() const {
  std::string out = error;
  for (const PairFit& p : pairs) {
    if (!p.fitted && !p.problem.empty()) out += (out.empty() ? "" : "\n") + p.problem;
  }
  return out;
}

CalibrationResult calibrateModel(const FlightRecording& recording, const CalibrationOptions& o) {
  CalibrationResult result;
  result.constants = o.base;
  result.control_delay = o.control_delay;
  const std::string invalid = o.validate();
  if (!invalid.empty()) {
    result.error = "invalid calibration options:\n" + invalid;
    return result;
  }
  const Windows w = windowsOf(o);
  const int longest = std::max({w.horizontal, w.attitude, w.yaw, w.vertical});
  const double min_duration = (longest + 2 * w.margin + 2) * o.recording.grid_step;
  const Prepared p = prepare(recording, o.recording, min_duration);
  result.segments = p.segments.size();
  result.navdata_used = p.packets;
  result.flight_time = p.flight_time;
  if (!p.error.empty()) {
    result.error = p.error;
    return result;
  }
  const std::vector<CommandSample> cmds = cleanCommands(recording.commands);
  result.commands = cmds.size();

  std::vector<Signals> sig;
  sig.reserve(p.segments.size());
  for (const Segment& s : p.segments) sig.push_back(signalsOf(s, o.recording, o.tilt_excitation));

  Rows horizontal;
  for (const Signals& g : sig) horizontalRows(g, w, horizontal);
  result.pairs[static_cast<int>(ModelPair::Horizontal)] =
      finishPair(ModelPair::Horizontal, horizontal, o, p.flight_time);

  // The control delay: the one at which the command-driven pairs that are excited fit best together.
  double delay = o.control_delay;
  if (o.search_delay && !cmds.empty()) {
    const CommandPairRows first = commandRows(p, sig, cmds, o, w, o.delay_min);
    const double need = o.min_excited_time / o.recording.grid_step;
    const bool use[3] = {static_cast<double>(first.attitude.excited) >= need,
                         static_cast<double>(first.yaw.excited) >= need,
                         static_cast<double>(first.vertical.excited) >= need};
    const int steps = static_cast<int>(std::floor((o.delay_max - o.delay_min) / o.delay_step + 1e-9));
    std::vector<double> cost(steps + 1, std::numeric_limits<double>::infinity());
    int best = -1;
    for (int k = 0; k <= steps; ++k) {
      const CommandPairRows r = k == 0 ? first : commandRows(p, sig, cmds, o, w, o.delay_min + k * o.delay_step);
      // -log likelihood of the delay with each pair's own residual variance: sum of n log(RSS) over the pairs,
      // n the pair's independent windows (overlapping windows share their data: rows * stride / window).
      double sum = 0.0;
      int used = 0;
      const Rows* rows[3] = {&r.attitude, &r.yaw, &r.vertical};
      const int lengths[3] = {w.attitude, w.yaw, w.vertical};
      for (int i = 0; i < 3; ++i) {
        if (!use[i]) continue;
        const LinearFit f = solve(*rows[i]);
        if (!f.solved || !(f.residual_rms > 0.0)) continue;
        const double independent = static_cast<double>(rows[i]->y.size()) * w.stride / lengths[i];
        sum += independent * std::log(f.residual_rms);
        ++used;
      }
      if (used > 0) cost[k] = sum;
      if (used > 0 && (best < 0 || cost[k] < cost[best])) best = k;
    }
    if (best >= 0) {
      delay = o.delay_min + best * o.delay_step;
      // Between grid delays: the vertex of the parabola through the best and its neighbours.
      if (best > 0 && best < steps && std::isfinite(cost[best - 1]) && std::isfinite(cost[best + 1])) {
        const double curvature = cost[best - 1] - 2.0 * cost[best] + cost[best + 1];
        if (curvature > 0.0) {
          delay += std::clamp(0.5 * (cost[best - 1] - cost[best + 1]) / curvature, -1.0, 1.0) * o.delay_step;
        }
      }
    }
  }
  result.control_delay = delay;

  const CommandPairRows r = commandRows(p, sig, cmds, o, w, delay);
  result.pairs[static_cast<int>(ModelPair::Attitude)] = finishPair(ModelPair::Attitude, r.attitude, o, p.flight_time);
  result.pairs[static_cast<int>(ModelPair::Yaw)] = finishPair(ModelPair::Yaw, r.yaw, o, p.flight_time);
  result.pairs[static_cast<int>(ModelPair::Vertical)] = finishPair(ModelPair::Vertical, r.vertical, o, p.flight_time);
  if (cmds.empty()) {
    for (ModelPair q : {ModelPair::Attitude, ModelPair::Yaw, ModelPair::Vertical}) {
      result.pairs[static_cast<int>(q)].problem =
          std::string(modelPairName(q)) + ": the recording has no commands (cmd_vel)";
    }
  }

  result.pairs[static_cast<int>(ModelPair::Horizontal)].residual_unit = "m/s";
  result.pairs[static_cast<int>(ModelPair::Attitude)].residual_unit = "rad";
  result.pairs[static_cast<int>(ModelPair::Yaw)].residual_unit = "rad";
  result.pairs[static_cast<int>(ModelPair::Vertical)].residual_unit =
      o.recording.vertical_source == VerticalSpeedSource::Altitude ? "m" : "m/s";

  ModelConstants& c = result.constants;
  const PairFit* f = result.pairs.data();
  if (f[0].fitted) { c.c1 = f[0].rate; c.c2 = f[0].gain; }
  if (f[1].fitted) { c.c3 = f[1].rate; c.c4 = f[1].gain; }
  if (f[2].fitted) { c.c5 = f[2].rate; c.c6 = f[2].gain; }
  if (f[3].fitted) { c.c7 = f[3].rate; c.c8 = f[3].gain; }
  return result;
}

PredictionScore scorePrediction(const FlightRecording& recording, const ModelConstants& constants,
                                const PredictionScoreOptions& o) {
  PredictionScore score;
  std::string invalid = o.validate();
  const char* bad_constants = constants.invalidReason();
  if (*bad_constants) invalid += std::string(invalid.empty() ? "" : "\n") + bad_constants;
  if (!invalid.empty()) {
    score.error = "invalid score options or constants:\n" + invalid;
    return score;
  }
  const double h = o.recording.grid_step;
  const int margin = marginOf(o.recording);
  const int horizon = std::max(1, static_cast<int>(std::lround(o.horizon / h)));
  const int interval = std::max(1, static_cast<int>(std::lround(o.start_interval / h)));
  const Prepared p = prepare(recording, o.recording, (horizon + margin + 2) * h);
  if (!p.error.empty()) {
    score.error = p.error;
    return score;
  }
  const std::vector<CommandSample> cmds = cleanCommands(recording.commands);
  const int substeps = std::max(1, static_cast<int>(std::ceil(h / o.max_step - 1e-9)));
  double se_att = 0, se_yaw = 0, se_vel = 0, se_pos = 0, se_alt = 0;
  std::size_t steps = 0;
  for (const Segment& s : p.segments) {
    const int n = s.size();
    const int k = smoothingHalfWidth(o.recording);
    const std::vector<double> roll = smooth(s.roll, k), pitch = smooth(s.pitch, k), yaw = smooth(s.yaw, k);
    const std::vector<double> vx = smooth(s.vx, k), vy = smooth(s.vy, k);
    const std::vector<double> z = smooth(s.z, verticalHalfWidth(o.recording));
    const std::vector<double> yaw_rate = derivative(yaw, h);
    const std::vector<double> vz = o.recording.vertical_source == VerticalSpeedSource::Altitude
                                       ? derivative(z, h)
                                       : smooth(s.vz, k);
    const CommandGrid cg = commandGrid(s, cmds, h, o.control_delay, o.recording.command_hold);
    const std::vector<int> hover = countPrefix(cg.hover);
    for (int i0 = margin; i0 + horizon <= n - 1; i0 += interval) {
      if (!o.include_hover && !noneIn(hover, i0, i0 + horizon)) {
        ++score.hover_skipped;
        continue;
      }
      StateVector x;
      x << 0.0, 0.0, z[i0], vx[i0], vy[i0], vz[i0], roll[i0], pitch[i0], wrapAngle(yaw[i0]), yaw_rate[i0];
      double px = 0.0, py = 0.0;  // the recorded position: the integrated recorded velocity
      for (int j = 1; j <= horizon; ++j) {
        const int i = i0 + j;
        for (int q = 0; q < substeps; ++q) x = predictStep(x, cg.step_u[i - 1], h / substeps, constants);
        px += 0.5 * h * (s.vx[i - 1] + s.vx[i]);
        py += 0.5 * h * (s.vy[i - 1] + s.vy[i]);
        const double er = x[kRoll] - s.roll[i], ep = x[kPitch] - s.pitch[i];
        const double ey = wrapAngle(x[kYaw] - s.yaw[i]);
        const double evx = x[kVx] - s.vx[i], evy = x[kVy] - s.vy[i];
        const double ex = x[kX] - px, eyy = x[kY] - py;
        const double ez = x[kZ] - s.z[i];
        se_att += er * er + ep * ep;
        se_yaw += ey * ey;
        se_vel += evx * evx + evy * evy;
        se_pos += ex * ex + eyy * eyy;
        se_alt += ez * ez;
        ++steps;
      }
      ++score.horizons;
    }
  }
  if (steps == 0) {
    score.error = format("too few samples: no piece of continuous flight holds one %.2f s horizon", o.horizon);
    return score;
  }
  const double n1 = static_cast<double>(steps), n2 = 2.0 * n1;
  score.attitude_rms = std::sqrt(se_att / n2);
  score.yaw_rms = std::sqrt(se_yaw / n1);
  score.velocity_rms = std::sqrt(se_vel / n2);
  score.position_rms = std::sqrt(se_pos / n2);
  score.altitude_rms = std::sqrt(se_alt / n1);
  score.score = (score.attitude_rms / o.attitude_scale + score.yaw_rms / o.yaw_scale +
                 score.velocity_rms / o.velocity_scale + score.position_rms / o.position_scale +
                 score.altitude_rms / o.altitude_scale) /
                5.0;
  return score;
}

}  // namespace estimation
}  // namespace core
}  // namespace ardrone_nav
