// trajectory.csv through the writer thread: the same bytes in the same order
// as CsvFile::WriteRow on the caller's thread, whatever the batching, and
// I/O errors reach the caller.
#include <gtest/gtest.h>

#include <cstdlib>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "formation_io/trajectory_writer.hpp"
#include "test_support.hpp"

namespace formation::io {
namespace {

namespace fs = std::filesystem;

using test::ReadFile;

TrajectoryRow Row(long long k) {
  TrajectoryRow r;
  r.time_s = 0.01 * static_cast<double>(k / 3);
  r.robot_id = static_cast<int>(k % 3) + 1;
  r.nav_p_m = Vec2(std::sin(0.1 * k), -std::cos(0.3 * k) * 1e-7);
  r.nav_v_mps = Vec2(1.0 / (k + 1), 12345.678 * k);
  r.centre_p_m = Vec2(k, -k);
  r.zone_phase = static_cast<int>(k % 3);
  r.has_robot = k % 5 != 0;
  r.x_m = std::exp(0.01 * k);
  r.theta_rad = -0.5 * k;
  r.mode = static_cast<int>(k % 3);
  r.tau_right_Nm = 1e300 / (k + 1);
  return r;
}

TEST(TrajectoryWriter, WritesTheBytesOfCsvFileInOrder) {
  const fs::path dir = fs::temp_directory_path() / ("formation_tw_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  // Not a whole number of batches, several batches in flight.
  const long long rows = 7 * static_cast<long long>(TrajectoryWriter::kBatchRows) + 123;
  {
    CsvFile direct(dir / "direct.csv", "header");
    TrajectoryWriter threaded(dir / "threaded.csv", "header");
    for (long long k = 0; k < rows; ++k) {
      direct.WriteRow(Row(k));
      threaded.Write(Row(k));
      if (k == rows / 2) threaded.Drain();  // draining mid-way changes nothing
    }
    direct.Close();
    threaded.Close();
  }
  const std::string a = ReadFile(dir / "direct.csv"), b = ReadFile(dir / "threaded.csv");
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), rows + 1);
  EXPECT_TRUE(a == b) << "threaded output differs from CsvFile::WriteRow";
  fs::remove_all(dir);
}

TEST(TrajectoryWriter, AnIoErrorReachesTheCaller) {
  if (!fs::exists("/dev/full")) {
    // A skip on a developer's machine; with FORMATION_REQUIRE_ALL=1 (CI) every
    // test must run (docs/testing.md).
    const char* require_all = std::getenv("FORMATION_REQUIRE_ALL");
    if (require_all != nullptr && std::string(require_all) == "1") {
      FAIL() << "missing prerequisite: /dev/full";
    }
    GTEST_SKIP() << "missing prerequisite: /dev/full";
  }
  bool thrown = false;
  try {
    TrajectoryWriter w("/dev/full", "header");
    for (int k = 0; k < 200000; ++k) w.Write(Row(k));  // > the 1 MiB stdio buffer
    w.Close();
  } catch (const std::runtime_error& e) {
    thrown = true;
    EXPECT_NE(std::string(e.what()).find("/dev/full"), std::string::npos) << e.what();
  }
  EXPECT_TRUE(thrown);
}

}  // namespace
}  // namespace formation::io
