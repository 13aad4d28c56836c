#include "formation_io/run_directory.hpp"

#include <unistd.h>
#include <bit>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <ctime>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>

namespace formation::io {
namespace fs = std::filesystem;

namespace {

std::string Errno(const std::string& what, const fs::path& path) {
  return what + " " + path.string() + ": " + std::strerror(errno);
}

// ---------------------------------------------------------------------------
// Numbers: exactly what std::snprintf("%.10g") prints (C locale, round to
// nearest, ties to even on the exact binary value), about 8x faster than
// snprintf and 3-4x faster than std::to_chars(general, 10) of libstdc++ 12
// (measured on 1.66 M trajectory numbers). trajectory.csv is compared byte
// for byte between the simulator and the multi-process run, and both write
// through this code. Checked against snprintf by formation_bench_tests
// (random bit patterns, ties, powers of ten and their neighbours) and by the
// number_format fuzz target (tests/fuzz). Anything outside the exact 128-bit
// fast path (|x| < ~1e-13, |x| > ~1e38, subnormals, inf, nan) goes to
// std::to_chars(general, 10), which the standard defines as printf's %.10g.
// ---------------------------------------------------------------------------

using u128 = unsigned __int128;

/// Bytes a FormatG10 destination must have: at most 17 characters are
/// produced, but the digit copies move fixed blocks of 16 bytes.
constexpr size_t kNumberRoom = 48;

struct Pow10Table {
  u128 v[39];
  constexpr Pow10Table() : v{} {
    u128 p = 1;
    for (int i = 0; i < 39; ++i) {
      v[i] = p;
      p *= 10;
    }
  }
};
constexpr Pow10Table kPow10{};

constexpr char kTwoDigits[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

/// floor(x 10^k) for x = m 2^e2, whether rounding x 10^k to the nearest
/// integer (ties to even) goes up, and whether x 10^k is not an integer.
/// False when the exact product or quotient does not fit in 128 bits.
bool ScaleRound(std::uint64_t m, int e2, int k, std::uint64_t& t, bool& round_up, bool& inexact) {
  if (k >= 0) {
    if (k > 22 || e2 >= 0) return false;
    const int s = -e2;
    if (s > 127) return false;
    const u128 n = static_cast<u128>(m) * kPow10.v[k];
    const u128 q = n >> s;
    const u128 rem = n - (q << s);
    const u128 half = static_cast<u128>(1) << (s - 1);
    if (q >> 64) return false;
    t = static_cast<std::uint64_t>(q);
    round_up = rem > half || (rem == half && (t & 1));
    inexact = rem != 0;
    return true;
  }
  const int j = -k;
  if (j > 38) return false;
  u128 num, den;
  if (e2 >= 0) {
    if (e2 > 74) return false;
    num = static_cast<u128>(m) << e2;
    den = kPow10.v[j];
  } else {
    const int s = -e2;
    if (s > 60 || kPow10.v[j] >> (126 - s)) return false;
    num = m;
    den = kPow10.v[j] << s;
  }
  const u128 q = num / den;
  const u128 rem = num - q * den;
  if (q >> 64) return false;
  t = static_cast<std::uint64_t>(q);
  round_up = 2 * rem > den || (2 * rem == den && (t & 1));
  inexact = rem != 0;
  return true;
}

constexpr double kPow10d[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/// fl(|x| 10^k): one correctly rounded operation, since 10^|k| is exact.
double Scaled(double ax, int k) {
  return k >= 0 ? ax * kPow10d[k] : ax / kPow10d[-k];
}

char* Fallback(char* out, double x) {
  // The standard defines to_chars(general, precision) as printf's %.*g.
  return std::to_chars(out, out + 32, x, std::chars_format::general, 10).ptr;
}

/// Writes x as printf("%.10g", x) would; returns the end. `out` must have
/// kNumberRoom bytes.
[[gnu::always_inline]] inline char* FormatG10(char* out, double x) {
  const std::uint64_t bits = std::bit_cast<std::uint64_t>(x);
  const bool negative = bits >> 63;
  const int biased = static_cast<int>((bits >> 52) & 0x7ff);
  const std::uint64_t frac = bits & ((std::uint64_t{1} << 52) - 1);
  if (biased == 0 && frac == 0) {
    if (negative) *out++ = '-';
    *out++ = '0';
    return out;
  }
  if (biased == 0 || biased == 0x7ff) return Fallback(out, x);
  const std::uint64_t m = frac | (std::uint64_t{1} << 52);
  const int e2 = biased - 1075;
  // floor(log2 |x|) log10(2), rounded down: the decimal exponent E or E - 1.
  int e10 = ((e2 + 52) * 78913) >> 18;
  std::uint64_t q = 0;
  bool fast = false;
  // Fast path: y = fl(|x| 10^k) differs from the exact product by at most
  // half an ulp (2^-20 for y < 2^34), so unless y is that close to a
  // rounding tie or to the ends of [1e9, 1e10), rounding y gives the digits
  // of the exact value.
  if (e10 >= -13 && e10 <= 30) {
    const double ax = negative ? -x : x;
    double y = Scaled(ax, 9 - e10);
    if (y >= 1e10) {
      ++e10;
      y = Scaled(ax, 9 - e10);
    }
    if (y >= 1e9 + 0.5 && y < 1e10 - 0.5) {
      const std::uint64_t whole = static_cast<std::uint64_t>(y);
      const double fraction = y - static_cast<double>(whole);
      if (fraction < 0.5 - 0x1p-17 || fraction > 0.5 + 0x1p-17) {
        q = whole + (fraction > 0.5 ? 1 : 0);
        fast = true;
      }
    }
    if (!fast) e10 = ((e2 + 52) * 78913) >> 18;
  }
  if (!fast) {
    std::uint64_t t;
    bool up, inexact;
    if (!ScaleRound(m, e2, 9 - e10, t, up, inexact)) return Fallback(out, x);
    if (t >= 10000000000ull) {
      const std::uint64_t d = t % 10;
      t /= 10;
      up = d > 5 || (d == 5 && (inexact || (t & 1)));
      inexact = inexact || d != 0;
      ++e10;
    }
    if (t < 1000000000ull || t >= 10000000000ull) return Fallback(out, x);
    q = t + (up ? 1 : 0);
    if (q == 10000000000ull) {
      q = 1000000000ull;
      ++e10;
    }
  }
  // Ten digits of q; the copies below move fixed 16-byte blocks (hence
  // kNumberRoom).
  char d[32] = {};
  {
    // Two halves of five digits; each by fixed point: y = n ceil(2^32/10^4)
    // holds n/10^4 in its top 32 bits, and multiplying the fraction by 100
    // brings out the next two digits (exact for every n < 10^5).
    constexpr std::uint64_t kInv1e4 = (std::uint64_t{1} << 32) / 10000 + 1;
    constexpr std::uint64_t kLow = 0xffffffffull;
    const std::uint64_t hi = q / 100000, lo = q % 100000;
    std::uint64_t yh = hi * kInv1e4, yl = lo * kInv1e4;
    d[0] = static_cast<char>('0' + (yh >> 32));
    d[5] = static_cast<char>('0' + (yl >> 32));
    yh = (yh & kLow) * 100;
    yl = (yl & kLow) * 100;
    std::memcpy(d + 1, kTwoDigits + 2 * (yh >> 32), 2);
    std::memcpy(d + 6, kTwoDigits + 2 * (yl >> 32), 2);
    yh = (yh & kLow) * 100;
    yl = (yl & kLow) * 100;
    std::memcpy(d + 3, kTwoDigits + 2 * (yh >> 32), 2);
    std::memcpy(d + 8, kTwoDigits + 2 * (yl >> 32), 2);
  }
  // Significant digits without the trailing zeros: d[2..9] as eight bytes,
  // zero where the digit is '0'; the highest non-zero byte is the last digit.
  int nd;
  {
    std::uint64_t w;
    std::memcpy(&w, d + 2, 8);
    w ^= 0x3030303030303030ull;
    nd = w != 0 ? 10 - std::countl_zero(w) / 8 : (d[1] != '0' ? 2 : 1);
  }
  if (negative) *out++ = '-';
  if (e10 < -4 || e10 >= 10) {
    out[0] = d[0];
    out[1] = '.';
    std::memcpy(out + 2, d + 1, 16);
    out += nd > 1 ? nd + 1 : 1;
    int ex = e10;
    out[0] = 'e';
    out[1] = ex < 0 ? '-' : '+';
    out += 2;
    if (ex < 0) ex = -ex;
    if (ex >= 100) {
      *out++ = static_cast<char>('0' + ex / 100);
      ex %= 100;
    }
    std::memcpy(out, kTwoDigits + 2 * ex, 2);
    return out + 2;
  }
  if (e10 >= 0) {
    const int int_digits = e10 + 1;
    std::memcpy(out, d, 16);
    if (nd <= int_digits) return out + int_digits;
    out[int_digits] = '.';
    std::memcpy(out + int_digits + 1, d + int_digits, 16);
    return out + nd + 1;
  }
  const int zeros = -e10 - 1;
  std::memcpy(out, "0.000\0\0", 8);
  std::memcpy(out + 2 + zeros, d, 16);
  return out + 2 + zeros + nd;
}

/// Appends %.10g of x (a fixed format: equal doubles give equal bytes).
void AppendNumber(std::string& out, double x) {
  char buf[kNumberRoom];
  out.append(buf, static_cast<size_t>(FormatG10(buf, x) - buf));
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

std::string FormatNumber(double x) {
  std::string text;
  AppendNumber(text, x);
  return text;
}

std::string EventLine(double time_s, int robot_id, const std::string& event,
                      const std::string& detail) {
  std::string line;
  AppendNumber(line, time_s);
  line.append(",")
      .append(std::to_string(robot_id))
      .append(",")
      .append(event)
      .append(",")
      .append(detail);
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
  // At most 17 characters and a comma per column, built in a stack buffer
  // and written with one fwrite.
  char line[24 * (kNumberRoom + 1)];
  char* p = line;
  auto number = [&](double x) {
    *p++ = ',';
    p = FormatG10(p, x);
  };
  auto integer = [&](int x) {
    *p++ = ',';
    p = std::to_chars(p, p + 12, x).ptr;
  };
  p = FormatG10(p, r.time_s);
  integer(r.robot_id);
  for (double x : {r.nav_p_m.x(), r.nav_p_m.y(), r.nav_v_mps.x(), r.nav_v_mps.y(), r.centre_p_m.x(),
                   r.centre_p_m.y()}) {
    number(x);
  }
  integer(r.zone_phase);
  if (r.has_robot) {
    for (double x : {r.x_m, r.y_m, r.theta_rad, r.v_mps, r.omega_radps, r.ref_x_m, r.ref_y_m,
                     r.ref_theta_rad}) {
      number(x);
    }
    integer(r.mode);
    for (double x : {r.rho_e_m, r.phi_e_rad, r.theta_e_rad, r.tau_left_Nm, r.tau_right_Nm}) {
      number(x);
    }
  } else {
    static constexpr char kEmpty[] = ",,,,,,,,,,,,,,";  // 14 empty execution-layer columns
    std::memcpy(p, kEmpty, sizeof kEmpty - 1);
    p += sizeof kEmpty - 1;
  }
  *p++ = '\n';
  const size_t n = static_cast<size_t>(p - line);
  // Unlocked: a CsvFile is written by one thread.
  if (fwrite_unlocked(line, 1, n, file_) != n)
    throw std::runtime_error(Errno("cannot write", path_));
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

OutputExists::OutputExists(const fs::path& path)
    : std::runtime_error(path.string() + " already exists (use --force to replace it)") {}

void PrepareOutputDirectory(const fs::path& path, bool force) {
  std::error_code ec;
  const bool exists = fs::symlink_status(path, ec).type() != fs::file_type::not_found && !ec;
  if (exists && !force) throw OutputExists(path);
}

fs::path DefaultRunDirectory(const fs::path& scenario_path) {
  return fs::path("runs") / scenario_path.stem();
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
  // Until the run ends, status.json names the process writing it: a
  // directory left by a crash says who was writing it and since when.
  const auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char started[32];
  std::strftime(started, sizeof started, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  WriteJson("status.json", {{"status", "running"},
                            {"pid", static_cast<long long>(::getpid())},
                            {"started_utc", started}});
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

void RunDirectory::Commit() {
  Finish("complete", "");
}
void RunDirectory::Fail(const std::string& reason) {
  Finish("failed", reason);
}

void RunDirectory::Finish(const std::string& status, const std::string& reason) {
  finished_ = true;
  nlohmann::json doc = {{"status", status}};
  if (!reason.empty()) doc["reason"] = reason;
  WriteJson("status.json", doc);
  fs::remove_all(final_);
  fs::rename(partial_, final_);
}

}  // namespace formation::io
