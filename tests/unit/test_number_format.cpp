// The fast number formatter of the run directory (io, the speed-up of
// docs/benchmarks.md "Output") prints exactly what snprintf("%.10g") prints,
// for special values, boundaries, any bits, ties and short decimals.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "formation_io/run_directory.hpp"

namespace formation {
namespace {

// Through the public EventLine, which uses the formatter.
std::string FormatterReference(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g,7,e,d", x);
  return buf;
}

void ExpectFormatterSameAsPrintf(const std::vector<double>& xs) {
  long bad = 0;
  for (double x : xs) {
    const std::string got = io::EventLine(x, 7, "e", "d");
    const std::string want = FormatterReference(x);
    if (got != want) {
      if (++bad <= 10) ADD_FAILURE() << std::hexfloat << x << ": got " << got << ", want " << want;
    }
  }
  EXPECT_EQ(bad, 0) << "of " << xs.size();
}

TEST(NumberFormat, SpecialValuesAndBoundaries) {
  std::vector<double> xs = {0.0,
                            -0.0,
                            1.0,
                            -1.0,
                            0.1,
                            1e-5,
                            1e-4,
                            9.9999999995e-5,
                            1e10,
                            9999999999.5,
                            9999999999.7,
                            1e15,
                            1e16,
                            1e-300,
                            5e-324,
                            2.2250738585072014e-308,
                            std::numeric_limits<double>::max(),
                            std::numeric_limits<double>::infinity(),
                            -std::numeric_limits<double>::infinity(),
                            std::numeric_limits<double>::quiet_NaN(),
                            0.5,
                            2.5,
                            0.125,
                            123456789.05,
                            0.30000000000000004,
                            1234567890.5,
                            1234567891.5,
                            12345678905.0,
                            99999999995.0};
  // Powers of ten, 9.9999999995 times them, and their neighbours.
  for (int e = -320; e <= 308; ++e) {
    for (double base : {std::pow(10.0, e), 9.9999999995 * std::pow(10.0, e)}) {
      double lo = base, hi = base;
      for (int k = 0; k < 3; ++k) {
        xs.push_back(lo);
        xs.push_back(-hi);
        lo = std::nextafter(lo, 0.0);
        hi = std::nextafter(hi, std::numeric_limits<double>::infinity());
      }
    }
  }
  ExpectFormatterSameAsPrintf(xs);
}

TEST(NumberFormat, RandomDoublesTiesAndDecimals) {
  std::mt19937_64 rng(20240611);
  std::uniform_real_distribution<double> u(-100.0, 100.0);
  std::vector<double> xs;
  for (int i = 0; i < 400000; ++i) xs.push_back(std::bit_cast<double>(rng()));  // any bits
  for (int i = 0; i < 400000; ++i) xs.push_back(u(rng));
  for (int i = 0; i < 200000; ++i) {  // exact ties at the 11th digit, scaled by powers of two
    std::uint64_t n = 10000000000ull + rng() % 90000000000ull;
    n = n - n % 10 + 5;
    const int j = static_cast<int>(rng() % 40);
    xs.push_back(std::ldexp(static_cast<double>(n), -j));
    xs.push_back(std::ldexp(static_cast<double>(n), j));
  }
  for (int i = 0; i < 200000; ++i) {  // short decimals (times, gains)
    xs.push_back(static_cast<double>(rng() % 10000000) * 0.01);
    xs.push_back(static_cast<double>(rng() % 10000000) / 1000.0 *
                 std::pow(10.0, int(rng() % 30) - 15));
  }
  ExpectFormatterSameAsPrintf(xs);
}

}  // namespace
}  // namespace formation
