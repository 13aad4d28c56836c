#include "formation_dds/qos_object.hpp"

#include <new>
#include <utility>

#include "formation_dds/error.hpp"

namespace formation::dds {
namespace {

dds_qos_t* NewQos() {
  dds_qos_t* q = dds_create_qos();
  if (q == nullptr) throw std::bad_alloc();
  return q;
}

}  // namespace

Qos::Qos() : qos_(NewQos()) {}

Qos::~Qos() {
  if (qos_ != nullptr) dds_delete_qos(qos_);
}

Qos::Qos(const Qos& other) : qos_(NewQos()) {
  if (other.qos_ != nullptr) Check(dds_copy_qos(qos_, other.qos_), "dds_copy_qos");
}

Qos& Qos::operator=(const Qos& other) {
  if (this != &other) {
    Qos copy(other);
    std::swap(qos_, copy.qos_);
  }
  return *this;
}

Qos::Qos(Qos&& other) noexcept : qos_(std::exchange(other.qos_, nullptr)) {}

Qos& Qos::operator=(Qos&& other) noexcept {
  if (this != &other) std::swap(qos_, other.qos_);
  return *this;
}

}  // namespace formation::dds
