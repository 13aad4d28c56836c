// Fuzz target "ready": bytes on the wire of formation/ready (the start-up
// barrier), Cyclone's deserializer (fuzz_support.hpp), then what the
// barrier relies on: both names are string<64>, i.e. NUL-terminated inside
// their char[65] (Barrier::Poll reads them with strnlen), and the names it
// would file the announcement under.
#include <cstring>
#include <map>
#include <string>

#include "formation_transport/barrier.hpp"
#include "fuzz_support.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const formation::fuzz::CdrCodec codec(formation_msgs_Ready_desc);
  formation::fuzz::Decoded<formation_msgs_Ready> ready(codec);
  if (!ready.From(data, size)) return 0;
  const std::size_t node_len = strnlen(ready->node, sizeof ready->node);
  const std::size_t role_len = strnlen(ready->role, sizeof ready->role);
  if (node_len >= sizeof ready->node || role_len >= sizeof ready->role) {
    formation::fuzz::Finding("Cyclone delivered a Ready name without its terminator");
  }
  std::map<std::string, formation::transport::ReadyInfo> filed;  // Barrier::Poll
  formation::transport::ReadyInfo& r = filed[std::string(ready->node, node_len)];
  r.node = std::string(ready->node, node_len);
  r.role = std::string(ready->role, role_len);
  r.robot_id = ready->robot_id;
  r.pid = ready->pid;
  return 0;
}
