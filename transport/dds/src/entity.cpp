#include "formation_dds/entity.hpp"

#include <cstdio>

#include "formation_dds/error.hpp"

namespace formation::dds {
namespace {

// dds_delete of a handle whose parent was deleted first (or that was deleted
// through the C API) reports one of these, which is not an error for an owner:
// BAD_PARAMETER (handle unknown), ALREADY_DELETED (deletion in progress), and
// PRECONDITION_NOT_MET when that was the process's last participant (Cyclone
// then deinitializes itself and refuses every call).
bool IsAlreadyGone(dds_return_t rc) {
  return rc == DDS_RETCODE_BAD_PARAMETER || rc == DDS_RETCODE_ALREADY_DELETED ||
         rc == DDS_RETCODE_PRECONDITION_NOT_MET;
}

}  // namespace

void Entity::Delete() {
  if (handle_ <= 0) return;
  const dds_entity_t handle = std::exchange(handle_, 0);
  const dds_return_t rc = dds_delete(handle);
  if (rc < 0 && !IsAlreadyGone(rc)) Check(rc, "dds_delete");
}

void Entity::Reset() noexcept {
  if (handle_ <= 0) return;
  const dds_entity_t handle = std::exchange(handle_, 0);
  const dds_return_t rc = dds_delete(handle);
  if (rc < 0 && !IsAlreadyGone(rc)) {
    std::fprintf(stderr, "formation_transport: dds_delete(%d): %s\n", static_cast<int>(handle),
                 dds_strretcode(rc));
  }
}

uint32_t Entity::StatusMask() const {
  uint32_t mask = 0;
  Check(dds_get_status_mask(handle_, &mask), "dds_get_status_mask");
  return mask;
}

void Entity::SetStatusMask(uint32_t mask) {
  Check(dds_set_status_mask(handle_, mask), "dds_set_status_mask");
}

dds_instance_handle_t Entity::InstanceHandle() const {
  dds_instance_handle_t ih = 0;
  Check(dds_get_instance_handle(handle_, &ih), "dds_get_instance_handle");
  return ih;
}

}  // namespace formation::dds
