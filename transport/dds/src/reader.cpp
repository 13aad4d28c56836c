#include "formation_dds/reader.hpp"

namespace formation::dds {

std::string_view InstanceStateName(dds_instance_state_t state) noexcept {
  switch (state) {
    case DDS_IST_ALIVE:
      return "alive";
    case DDS_IST_NOT_ALIVE_DISPOSED:
      return "disposed";
    case DDS_IST_NOT_ALIVE_NO_WRITERS:
      return "no_writers";
  }
  return "unknown";
}

}  // namespace formation::dds
