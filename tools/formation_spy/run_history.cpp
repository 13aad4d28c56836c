#include "run_history.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <string_view>
#include <utility>

namespace formation::spy::scene {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kPlotSeries = 7;  // v, omega, rho_e, phi_e, theta_e, tau_left, tau_right

// A number of the message: rounded to 1e-4 of its unit (shorter text; far
// below what a plot shows), null if not finite. Written directly (the
// whole history is rebuilt every second: a JSON tree of 100 000 numbers
// cost the bridge's DDS thread far more than this).
void PutNumber(std::string& out, double v) {
  if (!std::isfinite(v)) {
    out += "null";
    return;
  }
  char buf[64];
  const double r = std::round(v * 1e4) / 1e4;
  std::to_chars_result res;
  if (std::abs(r) < 1e12) {
    res = std::to_chars(buf, buf + sizeof buf, r, std::chars_format::fixed, 4);
    char* end = res.ptr;  // drop trailing zeros and a trailing point
    while (end > buf && end[-1] == '0') --end;
    if (end > buf && end[-1] == '.') --end;
    res.ptr = end;
  } else {
    res = std::to_chars(buf, buf + sizeof buf, v);
  }
  const std::string_view text(buf, static_cast<std::size_t>(res.ptr - buf));
  out += (text == "-0" || text.empty()) ? std::string_view("0") : text;
}

void PutColumn(std::string& out, const char* key, const std::vector<double>& values) {
  out += '"';
  out += key;
  out += "\":[";
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i) out += ',';
    PutNumber(out, values[i]);
  }
  out += ']';
}

void KeepEven(std::vector<double>& v) {
  std::size_t n = 0;
  for (std::size_t i = 0; i < v.size(); i += 2) v[n++] = v[i];
  v.resize(n);
}

}  // namespace

RunHistory::RunHistory(HistoryParams params) : params_(params) {}

std::size_t RunHistory::ValuesPerPoint() const {
  std::size_t n = 3;  // t, radius error, gap error
  for (const auto& [id, s] : robots_) n += 2 + (s.plotted ? kPlotSeries : 0);
  return n;
}

std::size_t RunHistory::capacity() const {
  const std::size_t by_budget = params_.max_values / ValuesPerPoint();
  return std::max<std::size_t>(std::max<std::size_t>(params_.min_points, 2),
                               std::min(params_.max_points, by_budget));
}

std::size_t RunHistory::values() const {
  return points() * ValuesPerPoint();
}

bool RunHistory::TakeChanged() {
  const bool c = changed_;
  changed_ = false;
  return c;
}

void RunHistory::Clear() {
  last_step_ = -1;
  spacing_s_ = 0.0;
  thinned_ = 0;
  t_s_.clear();
  radius_error_m_.clear();
  gap_error_rad_.clear();
  robots_.clear();
  changed_ = true;
}

void RunHistory::Thin() {
  if (t_s_.size() < 3) return;
  const double span_s = t_s_.back() - t_s_.front();
  KeepEven(t_s_);
  KeepEven(radius_error_m_);
  KeepEven(gap_error_rad_);
  for (auto& [id, s] : robots_) {
    for (std::vector<double>* v : {&s.x_m, &s.y_m, &s.v_mps, &s.omega_radps, &s.rho_e_m,
                                   &s.phi_e_rad, &s.theta_e_rad, &s.tau_left_Nm, &s.tau_right_Nm})
      KeepEven(*v);
  }
  // New samples no closer than the kept ones are on average: the history
  // stays evenly thinned over the whole run.
  spacing_s_ = std::max(2.0 * spacing_s_, span_s / static_cast<double>(t_s_.size()));
  ++thinned_;
}

bool RunHistory::Add(const RunView& v) {
  if (!v.has_tick || !std::isfinite(v.time_s)) return false;
  if (!t_s_.empty() && v.time_s < t_s_.back()) Clear();  // a new run on the domain
  if (v.step == last_step_) return false;
  if (!t_s_.empty() && v.time_s - t_s_.back() < spacing_s_) return false;
  last_step_ = v.step;

  const std::size_t before = t_s_.size();
  int plotted = 0;
  for (const auto& [id, s] : robots_) plotted += s.plotted ? 1 : 0;
  for (const auto& [id, r] : v.robots) {
    if (!r.in_tick || robots_.count(id) != 0) continue;
    Series s;  // a robot seen for the first time: unknown before
    s.plotted = plotted < params_.plot_robots;
    plotted += s.plotted ? 1 : 0;
    s.x_m.assign(before, kNan);
    s.y_m.assign(before, kNan);
    if (s.plotted) {
      for (std::vector<double>* p : {&s.v_mps, &s.omega_radps, &s.rho_e_m, &s.phi_e_rad,
                                     &s.theta_e_rad, &s.tau_left_Nm, &s.tau_right_Nm})
        p->assign(before, kNan);
    }
    robots_.emplace(id, std::move(s));
  }

  t_s_.push_back(v.time_s);
  const FormationErrors fe = MeasureFormation(v);
  radius_error_m_.push_back(fe.known ? fe.radius_m : kNan);
  gap_error_rad_.push_back(fe.known ? fe.gap_rad : kNan);
  for (auto& [id, s] : robots_) {
    auto it = v.robots.find(id);
    const RobotView* r = it == v.robots.end() ? nullptr : &it->second;
    const bool here = r != nullptr && r->in_tick && r->pose.active;
    s.x_m.push_back(here ? r->pose.x_m : kNan);
    s.y_m.push_back(here ? r->pose.y_m : kNan);
    if (!s.plotted) continue;
    const bool out = here && r->has_output;
    s.v_mps.push_back(here ? r->pose.v_mps : kNan);
    s.omega_radps.push_back(here ? r->pose.omega_radps : kNan);
    s.rho_e_m.push_back(out ? r->output.rho_e_m : kNan);
    s.phi_e_rad.push_back(out ? r->output.phi_e_rad : kNan);
    s.theta_e_rad.push_back(out ? r->output.theta_e_rad : kNan);
    s.tau_left_Nm.push_back(out ? r->output.tau_left_Nm : kNan);
    s.tau_right_Nm.push_back(out ? r->output.tau_right_Nm : kNan);
  }
  while (t_s_.size() > capacity()) Thin();
  changed_ = true;
  return true;
}

std::string RunHistory::ToText() const {
  std::string out;
  out.reserve(values() * 8 + 256);
  out += '{';
  PutColumn(out, "t_s", t_s_);
  out += ',';
  PutColumn(out, "radius_error_m", radius_error_m_);
  out += ',';
  PutColumn(out, "gap_error_rad", gap_error_rad_);
  out += ",\"robots\":[";
  bool first = true;
  for (const auto& [id, s] : robots_) {
    out += first ? "{" : ",{";
    first = false;
    out += "\"robot_id\":" + std::to_string(id) + ",";
    PutColumn(out, "x_m", s.x_m);
    out += ',';
    PutColumn(out, "y_m", s.y_m);
    if (s.plotted) {
      const std::pair<const char*, const std::vector<double>*> plotted[] = {
          {"v_mps", &s.v_mps},
          {"omega_radps", &s.omega_radps},
          {"rho_e_m", &s.rho_e_m},
          {"phi_e_rad", &s.phi_e_rad},
          {"theta_e_rad", &s.theta_e_rad},
          {"tau_left_Nm", &s.tau_left_Nm},
          {"tau_right_Nm", &s.tau_right_Nm}};
      for (const auto& [key, column] : plotted) {
        out += ',';
        PutColumn(out, key, *column);
      }
    }
    out += '}';
  }
  out += "],\"spacing_s\":";
  out += Json(spacing_s_).dump();
  out += ",\"thinned\":" + std::to_string(thinned_);
  out += ",\"max_points\":" + std::to_string(capacity()) + "}";
  return out;
}

Json RunHistory::ToJson() const {
  return Json::parse(ToText());
}

std::string HistorySchema() {
  const Json nums = {{"type", "array"}, {"items", {{"type", {"number", "null"}}}}};
  Json robot = {{"type", "object"},
                {"properties",
                 {{"robot_id", {{"type", "integer"}}},
                  {"x_m", nums},
                  {"y_m", nums},
                  {"v_mps", nums},
                  {"omega_radps", nums},
                  {"rho_e_m", nums},
                  {"phi_e_rad", nums},
                  {"theta_e_rad", nums},
                  {"tau_left_Nm", nums},
                  {"tau_right_Nm", nums}}},
                {"required", {"robot_id", "x_m", "y_m"}}};
  Json s = {{"title", "formation_view.History"},
            {"type", "object"},
            {"properties",
             {{"t_s", nums},
              {"radius_error_m", nums},
              {"gap_error_rad", nums},
              {"robots", {{"type", "array"}, {"items", robot}}},
              {"spacing_s", {{"type", "number"}}},
              {"thinned", {{"type", "integer"}}},
              {"max_points", {{"type", "integer"}}}}},
            {"required", {"t_s", "radius_error_m", "gap_error_rad", "robots"}}};
  return s.dump();
}

}  // namespace formation::spy::scene
