// Test main: forces the loopback-only Cyclone configuration (whatever the
// environment says) so the tests never touch the external network, and
// reports the private domain id. With --echo-robot <domain> <robot_id> it is
// the child process of crossprocess_test.cpp instead.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>

#include "formation_dds/config.hpp"
#include "test_util.hpp"

namespace formation::transport::testing {
int RunEchoRobot(dds_domainid_t domain, int32_t robot_id);
}  // namespace formation::transport::testing

int main(int argc, char** argv) {
  const std::string xml = formation::dds::LoopbackConfigXml(16);
  if (setenv("CYCLONEDDS_URI", xml.c_str(), 1) != 0) {
    std::perror("setenv(CYCLONEDDS_URI)");
    return 2;
  }
  if (argc == 4 && std::strcmp(argv[1], "--echo-robot") == 0) {
    try {
      return formation::transport::testing::RunEchoRobot(
          static_cast<dds_domainid_t>(std::stoul(argv[2])), std::stoi(argv[3]));
    } catch (const std::exception& e) {
      std::fprintf(stderr, "echo robot: %s\n", e.what());
      return 5;
    }
  }
  ::testing::InitGoogleTest(&argc, argv);
  std::printf("formation_transport_tests: DDS domain %u (loopback only)\n",
              static_cast<unsigned>(formation::transport::testing::TestDomain()));
  return RUN_ALL_TESTS();
}
