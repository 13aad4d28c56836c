#include "formation_launch/domain_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <filesystem>
#include <system_error>
#include <utility>

namespace formation::launch {

std::string DomainLockDirectory() {
  const char* tmp = std::getenv("TMPDIR");
  return std::string(tmp != nullptr && *tmp != '\0' ? tmp : "/tmp") + "/formation_dds_domains";
}

DomainLock::DomainLock(DomainLock&& other) noexcept
    : domain_(std::exchange(other.domain_, -1)), fd_(std::exchange(other.fd_, -1)) {}

DomainLock& DomainLock::operator=(DomainLock&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    domain_ = std::exchange(other.domain_, -1);
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

DomainLock::~DomainLock() {
  if (fd_ >= 0) ::close(fd_);
}

std::optional<DomainLock> DomainLock::TryTake(int domain) {
  const std::string dir = DomainLockDirectory();
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::system_error(ec, "cannot make " + dir);
  const std::string path = dir + "/" + std::to_string(domain) + ".lock";
  // Not O_CLOEXEC: the processes of the run inherit the descriptor and keep
  // the domain locked while any of them lives.
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT, 0666);
  if (fd < 0) throw std::system_error(errno, std::generic_category(), "cannot open " + path);
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return std::nullopt;
  }
  return DomainLock(domain, fd);
}

std::optional<DomainLock> DomainLock::TakeFree(int first, int last) {
  const int step = first <= last ? 1 : -1;
  for (int d = first;; d += step) {
    if (auto lock = TryTake(d)) return lock;
    if (d == last) return std::nullopt;
  }
}

}  // namespace formation::launch
