#include "formation_dds/error.hpp"

#include <string>

namespace formation::dds {
namespace {

std::string FormatMessage(dds_return_t rc, std::string_view attempted) {
  std::string message(attempted);
  message += ": ";
  message += dds_strretcode(rc);
  return message;
}

}  // namespace

DdsError::DdsError(dds_return_t rc, std::string_view attempted)
    : std::runtime_error(FormatMessage(rc, attempted)), rc_(rc) {}

dds_return_t Check(dds_return_t rc, std::string_view what, std::string_view subject) {
  if (rc < 0) {
    std::string attempted(what);
    attempted += " '";
    attempted += subject;
    attempted += "'";
    throw DdsError(rc, attempted);
  }
  return rc;
}

}  // namespace formation::dds
