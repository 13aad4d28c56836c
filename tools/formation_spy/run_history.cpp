#include "run_history.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace formation::spy::scene {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr std::size_t kPlotSeries = 7;  // v, omega, rho_e, phi_e, theta_e, tau_left, tau_right

// A number of the message: rounded to 1e-4 of its unit (shorter text; far
// below what a plot shows), null if not finite.
Json Rounded(double v) {
  if (!std::isfinite(v)) return nullptr;
  const double r = std::round(v * 1e4) / 1e4;
  return r == 0.0 ? 0.0 : r;  // no "-0.0"
}

Json Column(const std::vector<double>& values) {
  Json a = Json::array();
  for (double v : values) a.push_back(Rounded(v));
  return a;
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

Json RunHistory::ToJson() const {
  Json j;
  j["t_s"] = Column(t_s_);
  j["radius_error_m"] = Column(radius_error_m_);
  j["gap_error_rad"] = Column(gap_error_rad_);
  Json robots = Json::array();
  for (const auto& [id, s] : robots_) {
    Json r;
    r["robot_id"] = id;
    r["x_m"] = Column(s.x_m);
    r["y_m"] = Column(s.y_m);
    if (s.plotted) {
      r["v_mps"] = Column(s.v_mps);
      r["omega_radps"] = Column(s.omega_radps);
      r["rho_e_m"] = Column(s.rho_e_m);
      r["phi_e_rad"] = Column(s.phi_e_rad);
      r["theta_e_rad"] = Column(s.theta_e_rad);
      r["tau_left_Nm"] = Column(s.tau_left_Nm);
      r["tau_right_Nm"] = Column(s.tau_right_Nm);
    }
    robots.push_back(std::move(r));
  }
  j["robots"] = std::move(robots);
  j["spacing_s"] = spacing_s_;
  j["thinned"] = thinned_;
  j["max_points"] = capacity();
  return j;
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
