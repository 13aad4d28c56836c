// Move-only owner of one Cyclone DDS entity handle.
#pragma once

#include <dds/dds.h>

#include <cstdint>
#include <utility>

namespace formation::dds {

// Owns a dds_entity_t and calls dds_delete on it when destroyed.
//
// Deletion order does not matter: deleting a participant deletes all its
// children in Cyclone, and the later dds_delete of a child's (now dangling)
// handle returns BAD_PARAMETER / ALREADY_DELETED, which the destructor
// tolerates. Any other failure in a destructor is reported on stderr (a
// destructor cannot throw); use Delete() to get an exception instead.
class Entity {
 public:
  Entity() noexcept = default;
  // Takes ownership of `handle` (must be > 0, i.e. already Check()ed).
  explicit Entity(dds_entity_t handle) noexcept : handle_(handle) {}
  ~Entity() { Reset(); }

  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  Entity& operator=(Entity&& other) noexcept {
    if (this != &other) {
      Reset();
      handle_ = std::exchange(other.handle_, 0);
    }
    return *this;
  }

  // The raw handle for C API calls; 0 when empty (moved from or deleted).
  dds_entity_t Handle() const noexcept { return handle_; }
  explicit operator bool() const noexcept { return handle_ > 0; }

  // dds_delete now; throws DdsError on failure (an already deleted entity,
  // e.g. because its participant was deleted first, is not a failure).
  void Delete();
  // dds_delete now without throwing (what the destructor does).
  void Reset() noexcept;
  // Gives up ownership without deleting.
  dds_entity_t Release() noexcept { return std::exchange(handle_, 0); }

  // dds_get_status_mask / dds_set_status_mask: which DDS_*_STATUS bits make
  // the entity trigger when attached to a WaitSet.
  uint32_t StatusMask() const;
  void SetStatusMask(uint32_t mask);
  // dds_get_instance_handle: the entity's GUID-derived handle, e.g. to compare
  // with dds_liveliness_changed_status_t::last_publication_handle.
  dds_instance_handle_t InstanceHandle() const;

 private:
  dds_entity_t handle_ = 0;
};

}  // namespace formation::dds
