// Fuzz target "number_format": formation_io's own %.10g (io/src/
// run_directory.cpp, FormatG10, reached through io::EventLine), which writes
// every double of trajectory.csv and events.csv, including the values the
// world receives from the robots over DDS. The bytes are read as doubles
// (8 bytes each, native order); each must print exactly as
// std::snprintf("%.10g") prints it (the format's own contract: equal
// doubles print equal bytes in the simulator and the world node alike).
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  formation::fuzz::ByteReader in(data, size);
  do {
    formation::fuzz::CheckNumberFormat(in.Double());
  } while (in.Remaining() > 0);
  return 0;
}
