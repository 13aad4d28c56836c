// Helpers shared by the transport tests.
#pragma once

#include <dds/dds.h>

#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "formation_transport/transport.hpp"

namespace formation::transport::testing {

// The private domain id of this test process: FORMATION_TEST_DDS_DOMAIN if
// set, else 100 + pid % 100 (so parallel runs do not see each other).
dds_domainid_t TestDomain();

// How long a test waits for a sample it expects.
inline constexpr dds::Duration kTimeout = std::chrono::seconds(2);

// `haystack` contains `needle`.
inline bool Contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

// Bit-for-bit equality of two doubles (NaN payloads and -0.0 included).
inline bool BitEq(double a, double b) {
  return std::bit_cast<uint64_t>(a) == std::bit_cast<uint64_t>(b);
}

// A double with a distinctive bit pattern for index i and field f; the first
// few values are special (NaN with payload, -0, denormal, infinities, ...).
double Pattern(std::size_t i, std::size_t f);

// Waits (on a waitset + read condition) until `reader` has delivered at least
// `want` samples to on_sample or `timeout` expired; returns how many it did.
template <class T, class F>
std::size_t TakeWithin(const dds::Participant& participant, dds::Reader<T>& reader,
                       std::size_t want, dds::Duration timeout, F&& on_sample) {
  dds::ReadCondition condition(reader, DDS_ANY_STATE);
  dds::WaitSet waitset(participant);
  waitset.Attach(condition, 1);
  const dds_time_t deadline = dds::DeadlineFromNow(timeout);
  std::size_t total = 0;
  for (;;) {
    total += reader.Take(on_sample);
    if (total >= want) return total;
    std::array<dds_attach_t, 1> tags{};
    if (waitset.WaitUntil(tags, deadline) == 0) return total + reader.Take(on_sample);
  }
}

}  // namespace formation::transport::testing
