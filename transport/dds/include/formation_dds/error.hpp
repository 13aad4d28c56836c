// Error handling for the Cyclone DDS C API: every return code is checked and
// failures become DdsError exceptions.
#pragma once

#include <dds/dds.h>

#include <stdexcept>
#include <string>
#include <string_view>

namespace formation::dds {

// A failed Cyclone DDS call. what() is "<what was attempted>: <dds_strretcode(rc)>",
// e.g. "dds_create_topic 'bad name': Bad Parameter".
class DdsError : public std::runtime_error {
 public:
  DdsError(dds_return_t rc, std::string_view attempted);

  // The (negative) DDS_RETCODE_* value returned by the C API.
  dds_return_t code() const noexcept { return rc_; }

 private:
  dds_return_t rc_;
};

// Throws DdsError if rc < 0, otherwise returns rc unchanged (entity handles and
// counts are non-negative return values of the same type). The message is only
// formed on failure, so Check costs nothing on the success path.
inline dds_return_t Check(dds_return_t rc, std::string_view what) {
  if (rc < 0) throw DdsError(rc, what);
  return rc;
}

// As Check(rc, what) with the subject (topic name, node name, ...) quoted after
// `what`: "<what> '<subject>': <dds_strretcode(rc)>".
dds_return_t Check(dds_return_t rc, std::string_view what, std::string_view subject);

}  // namespace formation::dds
