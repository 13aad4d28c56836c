// Qos: the owning wrapper over dds_qos_t. The project's profiles are in
// qos.hpp (transport/protocol).
#pragma once

#include <dds/dds.h>

namespace formation::dds {

// Owning, copyable, movable wrapper over dds_qos_t (dds_create_qos /
// dds_copy_qos / dds_delete_qos).
class Qos {
 public:
  // Empty QoS: every policy unset (the entity's defaults apply).
  Qos();
  ~Qos();
  Qos(const Qos& other);
  Qos& operator=(const Qos& other);
  Qos(Qos&& other) noexcept;
  Qos& operator=(Qos&& other) noexcept;

  // For dds_qset_* / dds_qget_* and dds_create_*; never null unless moved from.
  dds_qos_t* get() noexcept { return qos_; }
  const dds_qos_t* get() const noexcept { return qos_; }

 private:
  dds_qos_t* qos_;
};

}  // namespace formation::dds
