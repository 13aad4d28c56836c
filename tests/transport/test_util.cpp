#include "test_util.hpp"

#include <unistd.h>

#include <cstdlib>
#include <limits>
#include <string>

namespace formation::transport::testing {

dds_domainid_t TestDomain() {
  if (const char* env = std::getenv("FORMATION_TEST_DDS_DOMAIN"); env != nullptr && *env != '\0') {
    return static_cast<dds_domainid_t>(std::stoul(env));
  }
  return static_cast<dds_domainid_t>(100 + getpid() % 100);
}

double Pattern(std::size_t i, std::size_t f) {
  const std::size_t k = i * 31 + f;
  switch (k % 64) {
    case 0:
      return std::bit_cast<double>(uint64_t{0x7ff8000000000123});  // quiet NaN with payload
    case 1:
      return -0.0;
    case 2:
      return std::numeric_limits<double>::denorm_min();
    case 3:
      return -std::numeric_limits<double>::infinity();
    case 4:
      return std::numeric_limits<double>::max();
    case 5:
      return 0.1;  // not exactly representable
    default:
      // Full 64-bit patterns of finite numbers: mantissa bits all over.
      return std::bit_cast<double>(uint64_t{0x3ff0000000000000} ^
                                   (uint64_t{0x9e3779b97f4a7c15} * (k + 1) >> 12)) *
             ((k & 1) ? -1.0 : 1.0);
  }
}

}  // namespace formation::transport::testing
