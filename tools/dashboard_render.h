#pragma once
/// Drawing of mimic-dashboard: a DashboardView (dashboard_model.h) as lines of text for a terminal of
/// a given size, and as one summary line for logs. Plain text: colours are added by the terminal
/// writer (dashboard.cc). A value that has not arrived yet is shown as "--".
/// Header-only (tools/*.cc are each an executable).

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <string>
#include <vector>

#include "tools/dashboard_model.h"

namespace mimic::tools {

struct RenderOptions {
  int cols = 80;           ///< terminal width, columns
  int rows = 24;           ///< terminal height, rows
  bool ascii = false;      ///< ASCII sparklines instead of Unicode blocks
  std::string dds;         ///< "domain 0 shm" for the header
  double refresh_hz = 4;   ///< for the header
};

/// Columns `s` takes on a terminal (UTF-8: one per code point).
inline size_t DisplayWidth(const std::string& s) {
  size_t w = 0;
  for (unsigned char c : s) w += (c & 0xC0) != 0x80;
  return w;
}

/// `s` cut to at most `cols` columns (never inside a UTF-8 sequence).
inline std::string FitWidth(const std::string& s, size_t cols) {
  size_t w = 0;
  for (size_t i = 0; i < s.size(); ++i) {
    if ((static_cast<unsigned char>(s[i]) & 0xC0) != 0x80) {
      if (w == cols) return s.substr(0, i);
      ++w;
    }
  }
  return s;
}

/// The newest `width` values as a sparkline scaled from 0 to their maximum; NaN is a blank.
inline std::string Sparkline(const std::vector<double>& values, size_t width, bool ascii) {
  static const char* kBlocks[] = {"▁", "▂", "▃", "▄", "▅", "▆", "▇", "█"};
  static const char kAscii[] = ".:;+=xX#";
  const size_t n = std::min(width, values.size());
  const size_t first = values.size() - n;
  double top = 0;
  for (size_t i = first; i < values.size(); ++i) {
    if (std::isfinite(values[i])) top = std::max(top, values[i]);
  }
  std::string out;
  for (size_t i = first; i < values.size(); ++i) {
    const double v = values[i];
    if (!std::isfinite(v)) {
      out += ' ';
      continue;
    }
    const int level = top > 0 ? std::clamp(static_cast<int>(std::lround(std::max(v, 0.0) / top * 7.0)), 0, 7) : 0;
    if (ascii) {
      out += kAscii[level];
    } else {
      out += kBlocks[level];
    }
  }
  return out;
}

namespace render_detail {

inline std::string Fmt(const char* format, ...) __attribute__((format(printf, 1, 2)));
inline std::string Fmt(const char* format, ...) {
  char buf[512];
  va_list args;
  va_start(args, format);
  std::vsnprintf(buf, sizeof(buf), format, args);
  va_end(args);
  return buf;
}

/// A number with `decimals` in a field of `width`, or "--" when not valid.
inline std::string Num(bool valid, double v, int width, int decimals) {
  if (!valid) return Fmt("%*s", width, "--");
  return Fmt("%*.*f", width, decimals, v);
}

inline std::string Count(uint64_t v, int width) { return Fmt("%*llu", width, static_cast<unsigned long long>(v)); }

inline double Deg(double rad) { return rad * 180.0 / M_PI; }

}  // namespace render_detail

/// The fidelity line: the robot against the performer over the window (lag 0, best lag, the lag, the
/// worst joint), or "--" before both have arrived.
inline std::string FidelityLine(const DashboardView& v) {
  using render_detail::Deg;
  using render_detail::Fmt;
  const auto& f = v.fidelity;
  if (!f.enabled) return "fidelity off (no joint model)";
  const auto& l = f.live;
  if (!l.valid) return "fidelity robot vs performer: -- (needs mimic/body_pose and mimic/plant_state)";
  return Fmt("fidelity robot vs performer, last %.0f s: lag 0 RMS %.2f deg max %.1f | best lag %.0f ms%s RMS %.2f deg "
             "max %.1f | worst %s %.1f deg | %lld ticks",
             l.window, Deg(l.rms_zero), Deg(l.max_zero), l.lag * 1e3, l.best_at_limit ? " (limit)" : "",
             Deg(l.rms_best), Deg(l.max_best), f.worst_name.c_str(), Deg(l.worst_rms),
             static_cast<long long>(l.compared));
}

/// The nodes' clock offsets from the dashboard's (round trips, nodes/clock_probe.h), those beyond the
/// threshold flagged.
inline std::string ClockLine(const DashboardView& v) {
  using render_detail::Fmt;
  std::string line = Fmt("clocks   offset from this host's (round trip), flagged beyond %.1f ms:",
                         static_cast<double>(v.clock_threshold_ns) * 1e-6);
  if (v.clocks.empty()) return line + " -- (no answer yet)";
  for (const auto& c : v.clocks) {
    std::string name = c.name.rfind("mimic-", 0) == 0 ? c.name.substr(6) : c.name;
    line += Fmt(" %s %+.2f ms (rtt %.2f)%s", name.c_str(), static_cast<double>(c.offset_ns) * 1e-6,
                static_cast<double>(c.round_trip_ns) * 1e-6, c.flagged ? " OFFSET: stamps not comparable" : "");
  }
  return line;
}

/// The dashboard screen: one string per row (no escapes, at most opts.cols columns, at most opts.rows).
inline std::vector<std::string> RenderScreen(const DashboardView& v, const RenderOptions& opts) {
  using render_detail::Count;
  using render_detail::Fmt;
  using render_detail::Num;
  std::vector<std::string> lines;
  const size_t cols = static_cast<size_t>(std::max(opts.cols, 20));

  lines.push_back(Fmt("mimic-dashboard  %s  up %.0f s  %dx%d  window %.0f s  refresh %.0f Hz  (q quits)",
                      opts.dds.c_str(), v.uptime_s, opts.cols, opts.rows, v.window_s, opts.refresh_hz));
  std::string nodes = "nodes:";
  for (const auto& n : v.nodes) {
    nodes += Fmt("  %s %s", n.name, NodeStateText(n.state));
    if (n.restarts) nodes += Fmt(" (back %llu)", static_cast<unsigned long long>(n.restarts));
  }
  if (v.model.valid) {
    nodes += Fmt("   model \"%s\" %u markers seq %llu", v.model.name.c_str(), v.model.num_markers,
                 static_cast<unsigned long long>(v.model.seq));
  } else {
    nodes += "   model --";
  }
  lines.push_back(nodes);
  lines.push_back("");

  lines.push_back("topic                  rate Hz   received      lost  out-of-order  restarts  writers (alive/matched)  last");
  for (const auto& s : v.streams) {
    const std::string writers = Fmt("%d/%d", s.alive_writers, s.matched_writers);
    const std::string age = s.age_s < 0 ? std::string("--") : Fmt("%.1f s", s.age_s);
    lines.push_back(Fmt("%-20s %9.1f %10s %9s %13s %9s  %-23s %6s", s.topic, s.rate_hz, Count(s.received, 10).c_str(),
                        Count(s.dropped, 9).c_str(), Count(s.out_of_order, 13).c_str(), Count(s.restarts, 9).c_str(),
                        writers.c_str(), age.c_str()));
  }
  lines.push_back("");

  lines.push_back(Fmt("latency, ms, last %.0f s (CLOCK_MONOTONIC stamps: cross-host figures need synchronised "
                      "clocks, PTP/chrony)", v.window_s));
  const std::string stage_head = "stage                        p50      p99      max        n  from            ";
  lines.push_back(stage_head + "p99 per second");
  for (int st = 0; st < kNumStages; ++st) {
    const auto& s = v.stages[st];
    const bool ok = s.ns.valid;
    std::string source = ok ? std::string(s.source) : std::string("--");
    if (source.rfind("mimic/", 0) == 0) source = source.substr(6);
    std::string line = Fmt("%-24s %8s %8s %8s %8s  %-14s  ", kStageNames[st], Num(ok, s.ns.p50 * 1e-6, 8, 3).c_str(),
                           Num(ok, s.ns.p99 * 1e-6, 8, 3).c_str(), Num(ok, s.ns.max * 1e-6, 8, 3).c_str(),
                           ok ? Count(s.ns.count, 8).c_str() : "      --", source.c_str());
    const size_t room = cols > DisplayWidth(line) + 1 ? cols - DisplayWidth(line) - 1 : 0;
    line += ok ? Sparkline(s.history, room, opts.ascii) : std::string("--");
    if (s.negative) line += Fmt("  %llu negative: clocks?", static_cast<unsigned long long>(s.negative));
    if (s.clock_skew_ns) line += Fmt("  CLOCKS %+.1f ms apart", static_cast<double>(s.clock_skew_ns) * 1e-6);
    lines.push_back(line);
  }
  lines.push_back("");

  const auto& ik = v.ik;
  lines.push_back(Fmt("ik       iterations p50 %s max %s | residual median p50 %s mm max %s mm | solve p50 %s ms | "
                      "reinit %s held %s failed %s flips %s | skipped %s | markers %s",
                      Num(ik.iterations.valid, ik.iterations.p50, 1, 0).c_str(),
                      Num(ik.iterations.valid, ik.iterations.max, 1, 0).c_str(),
                      Num(ik.residual_median_m.valid, ik.residual_median_m.p50 * 1e3, 1, 2).c_str(),
                      Num(ik.residual_median_m.valid, ik.residual_median_m.max * 1e3, 1, 2).c_str(),
                      Num(ik.solve_ns.valid, ik.solve_ns.p50 * 1e-6, 1, 3).c_str(),
                      ik.valid ? Count(ik.reinitialisations, 1).c_str() : "--",
                      ik.valid ? Count(ik.held, 1).c_str() : "--", ik.valid ? Count(ik.failed, 1).c_str() : "--",
                      ik.valid ? Count(ik.flips, 1).c_str() : "--", ik.valid ? Count(ik.frames_skipped, 1).c_str() : "--",
                      v.markers_valid && ik.valid ? Fmt("%u/%u", ik.markers_used, v.markers_total).c_str() : "--"));
  const auto& lim = v.limiter;
  lines.push_back(Fmt("limiter  %s | saturations %s | saturated now %s%s | hold commands %s | transition commands %s",
                      lim.valid ? CommandStatusText(lim.status) : "--",
                      lim.valid ? Count(lim.saturations, 1).c_str() : "--",
                      lim.valid ? Fmt("%d", lim.saturated_now).c_str() : "--",
                      lim.saturated_now ? (" (" + lim.saturated_names + ")").c_str() : "",
                      lim.valid ? Count(lim.hold_commands, 1).c_str() : "--",
                      lim.valid ? Count(lim.transition_commands, 1).c_str() : "--"));
  const auto& pl = v.plant;
  lines.push_back(Fmt("plant    %s | transitions %s | tracking error rms p50 %s deg max %s deg | PD deadline misses %s | "
                      "torque sat %s | clamped %s | rejected %s | sim %s s",
                      pl.valid ? (pl.holding ? "HOLDING" : pl.transition ? "TRANSITION" : "tracking") : "--",
                      pl.valid ? Count(pl.transitions, 1).c_str() : "--",
                      Num(pl.tracking_error_rms.valid, render_detail::Deg(pl.tracking_error_rms.p50), 1, 3).c_str(),
                      Num(pl.tracking_error_rms.valid, render_detail::Deg(pl.tracking_error_rms.max), 1, 3).c_str(),
                      pl.valid ? Count(pl.missed_deadlines, 1).c_str() : "--",
                      pl.valid ? Count(pl.torque_saturations, 1).c_str() : "--",
                      pl.valid ? Count(pl.commands_clamped, 1).c_str() : "--",
                      pl.valid ? Count(pl.commands_rejected, 1).c_str() : "--",
                      Num(pl.valid, pl.sim_time, 1, 1).c_str()));
  lines.push_back(Fmt("markers  %s visible", v.markers_valid ? Fmt("%u/%u", v.markers_visible, v.markers_total).c_str()
                                                             : "--"));
  lines.push_back(FidelityLine(v));
  lines.push_back(Fmt("poses    rejected as bad: non-finite %s | out-of-order stamp %s | jumps > %.2f rad %s",
                      ik.valid ? Count(v.bad_poses.non_finite, 1).c_str() : "--",
                      ik.valid ? Count(v.bad_poses.out_of_order, 1).c_str() : "--", DashboardModel::kJumpTolerance,
                      ik.valid ? Count(v.bad_poses.jumps, 1).c_str() : "--"));
  lines.push_back(ClockLine(v));

  for (auto& l : lines) l = FitWidth(l, cols);
  if (lines.size() > static_cast<size_t>(std::max(opts.rows, 1))) lines.resize(static_cast<size_t>(opts.rows));
  return lines;
}

/// One line for logs (stdout not a terminal).
inline std::string SummaryLine(const DashboardView& v) {
  using render_detail::Fmt;
  using render_detail::Num;
  std::string line = Fmt("mimic-dashboard %.0fs | Hz", v.uptime_s);
  static const char* kShort[] = {"markers", "pose", "cmd", "plant", "latency", "model"};
  uint64_t lost = 0, ooo = 0, restarts = 0;
  for (int i = 0; i < kNumStreams; ++i) {
    if (i != static_cast<int>(Stream::kModel)) line += Fmt(" %s %.1f", kShort[i], v.streams[i].rate_hz);
    lost += v.streams[i].dropped;
    ooo += v.streams[i].out_of_order;
    restarts += v.streams[i].restarts;
  }
  line += Fmt(" | lost %llu ooo %llu restarts %llu", static_cast<unsigned long long>(lost),
              static_cast<unsigned long long>(ooo), static_cast<unsigned long long>(restarts));
  const auto& e2e = v.stages[static_cast<int>(Stage::kEndToEnd)].ns;
  line += Fmt(" | e2e ms p50 %s p99 %s max %s", Num(e2e.valid, e2e.p50 * 1e-6, 1, 3).c_str(),
              Num(e2e.valid, e2e.p99 * 1e-6, 1, 3).c_str(), Num(e2e.valid, e2e.max * 1e-6, 1, 3).c_str());
  line += Fmt(" | ik it %s res %s mm reinit %llu flips %llu", Num(v.ik.iterations.valid, v.ik.iterations.p50, 1, 0).c_str(),
              Num(v.ik.residual_median_m.valid, v.ik.residual_median_m.p50 * 1e3, 1, 2).c_str(),
              static_cast<unsigned long long>(v.ik.reinitialisations), static_cast<unsigned long long>(v.ik.flips));
  line += Fmt(" | limiter %s sat %llu", v.limiter.valid ? CommandStatusText(v.limiter.status) : "--",
              static_cast<unsigned long long>(v.limiter.saturations));
  line += Fmt(" | plant err %s deg miss %llu rejected %llu",
              Num(v.plant.tracking_error_rms.valid, render_detail::Deg(v.plant.tracking_error_rms.p50), 1, 3).c_str(),
              static_cast<unsigned long long>(v.plant.missed_deadlines),
              static_cast<unsigned long long>(v.plant.commands_rejected));
  if (v.fidelity.enabled && v.fidelity.live.valid) {
    const auto& l = v.fidelity.live;
    line += Fmt(" | fidelity rms0 %.2f deg lag %.0f ms rms %.2f deg worst %s", render_detail::Deg(l.rms_zero),
                l.lag * 1e3, render_detail::Deg(l.rms_best), v.fidelity.worst_name.c_str());
  } else {
    line += " | fidelity --";
  }
  line += Fmt(" | bad poses %llu/%llu/%llu", static_cast<unsigned long long>(v.bad_poses.non_finite),
              static_cast<unsigned long long>(v.bad_poses.out_of_order),
              static_cast<unsigned long long>(v.bad_poses.jumps));
  line += " | nodes";
  for (const auto& n : v.nodes) line += Fmt(" %s:%s", n.name, NodeStateText(n.state));
  int64_t largest = 0;
  for (const auto& c : v.clocks) largest = std::max<int64_t>(largest, std::abs(c.offset_ns));
  line += v.clocks.empty() ? std::string(" | clocks --")
                           : Fmt(" | clocks %zu, largest offset %.2f ms", v.clocks.size(), static_cast<double>(largest) * 1e-6);
  for (const auto& c : v.clocks) {
    if (c.flagged) line += Fmt(" | CLOCK %s offset %+.1f ms", c.name.c_str(), static_cast<double>(c.offset_ns) * 1e-6);
  }
  return line;
}

}  // namespace mimic::tools
