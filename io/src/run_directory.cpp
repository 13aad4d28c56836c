#include "formation_io/run_directory.hpp"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <unistd.h>

namespace formation::io {
namespace fs = std::filesystem;

namespace {

std::string Errno(const std::string& what, const fs::path& path) {
  return what + " " + path.string() + ": " + std::strerror(errno);
}

/// Appends %.10g of x (a fixed format: equal doubles give equal bytes).
void AppendNumber(std::string& out, double x) {
  char buf[32];
  const int n = std::snprintf(buf, sizeof buf, "%.10g", x);
  out.append(buf, static_cast<size_t>(n));
}

}  // namespace

const std::string& TrajectoryHeader() {
  static const std::string header =
      "time_s,robot_id,nav_x_m,nav_y_m,nav_vx_mps,nav_vy_mps,centre_x_m,centre_y_m,zone_phase,"
      "x_m,y_m,theta_rad,v_mps,omega_radps,ref_x_m,ref_y_m,ref_theta_rad,mode,"
      "rho_e_m,phi_e_rad,theta_e_rad,tau_left_Nm,tau_right_Nm";
  return header;
}

const std::string& EventsHeader() {
  static const std::string header = "time_s,robot_id,event,detail";
  return header;
}

std::string EventLine(double time_s, int robot_id, const std::string& event,
                      const std::string& detail) {
  std::string line;
  AppendNumber(line, time_s);
  line.append(",").append(std::to_string(robot_id)).append(",").append(event).append(",").append(detail);
  return line;
}

CsvFile::CsvFile(const fs::path& path, const std::string& header) : path_(path) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw std::runtime_error(Errno("cannot create", path));
  std::setvbuf(file_, nullptr, _IOFBF, 1 << 20);
  WriteLine(header);
}

CsvFile::~CsvFile() {
  if (file_) std::fclose(file_);
}

CsvFile::CsvFile(CsvFile&& other) noexcept : file_(other.file_), path_(std::move(other.path_)) {
  other.file_ = nullptr;
}

CsvFile& CsvFile::operator=(CsvFile&& other) noexcept {
  if (this != &other) {
    if (file_) std::fclose(file_);
    file_ = other.file_;
    path_ = std::move(other.path_);
    other.file_ = nullptr;
  }
  return *this;
}

void CsvFile::WriteLine(const std::string& line) {
  if (std::fwrite(line.data(), 1, line.size(), file_) != line.size() ||
      std::fputc('\n', file_) == EOF) {
    throw std::runtime_error(Errno("cannot write", path_));
  }
}

void CsvFile::WriteRow(const TrajectoryRow& r) {
  thread_local std::string line;
  line.clear();
  auto num = [&](double x) {
    line += ',';
    AppendNumber(line, x);
  };
  AppendNumber(line, r.time_s);
  line += ',';
  line += std::to_string(r.robot_id);
  num(r.nav_p_m.x());
  num(r.nav_p_m.y());
  num(r.nav_v_mps.x());
  num(r.nav_v_mps.y());
  num(r.centre_p_m.x());
  num(r.centre_p_m.y());
  line += ',';
  line += std::to_string(r.zone_phase);
  if (r.has_robot) {
    for (double x : {r.x_m, r.y_m, r.theta_rad, r.v_mps, r.omega_radps, r.ref_x_m, r.ref_y_m,
                     r.ref_theta_rad}) {
      num(x);
    }
    line += ',';
    line += std::to_string(r.mode);
    for (double x : {r.rho_e_m, r.phi_e_rad, r.theta_e_rad, r.tau_left_Nm, r.tau_right_Nm}) num(x);
  } else {
    line += ",,,,,,,,,,,,,,";  // 14 empty execution-layer columns
  }
  WriteLine(line);
}

void CsvFile::Close() {
  if (!file_) return;
  const bool ok = std::fflush(file_) == 0 && fsync(fileno(file_)) == 0;
  const int closed = std::fclose(file_);
  file_ = nullptr;
  if (!ok || closed != 0) throw std::runtime_error(Errno("cannot finish writing", path_));
}

void WriteFileAtomically(const fs::path& path, const std::string& text) {
  const fs::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(Errno("cannot create", tmp));
    out << text;
    out.flush();
    if (!out) throw std::runtime_error(Errno("cannot write", tmp));
  }
  fs::rename(tmp, path);
}

RunDirectory::RunDirectory(fs::path final_dir) : final_(std::move(final_dir)) {
  if (final_.empty()) throw std::runtime_error("empty output directory name");
  if (fs::exists(final_) && !fs::exists(final_ / "status.json")) {
    if (!fs::is_directory(final_) || !fs::is_empty(final_)) {
      throw std::runtime_error("refusing to replace " + final_.string() +
                               ": it exists and is not a run directory (no status.json)");
    }
  }
  partial_ = final_.string() + ".partial";
  fs::remove_all(partial_);
  fs::create_directories(partial_);
}

RunDirectory::~RunDirectory() {
  if (finished_) return;
  try {
    Finish("failed", "the run ended before it was committed");
  } catch (...) {
    // Nothing more can be done from a destructor; the .partial directory stays.
  }
}

void RunDirectory::WriteJson(const std::string& name, const nlohmann::json& doc) const {
  WriteFileAtomically(File(name), doc.dump(2) + "\n");
}

void RunDirectory::Commit() { Finish("complete", ""); }
void RunDirectory::Fail(const std::string& reason) { Finish("failed", reason); }

void RunDirectory::Finish(const std::string& status, const std::string& reason) {
  finished_ = true;
  nlohmann::json doc = {{"status", status}};
  if (!reason.empty()) doc["reason"] = reason;
  WriteJson("status.json", doc);
  fs::remove_all(final_);
  fs::rename(partial_, final_);
}

}  // namespace formation::io
