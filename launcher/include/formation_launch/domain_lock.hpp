// A private DDS domain per run: the domain's lock file
// ($TMPDIR/formation_dds_domains/D.lock, flock) is held for as long as the
// run uses the domain. The one place the project takes it; shell users call
// `formation_launch lock-domain` (it prints the domain and holds the lock
// until the reader of its output is gone).
#pragma once

#include <optional>
#include <string>

namespace formation::launch {

/// The lowest and highest domain the project takes (the ports of domain 230
/// end below 65 536 for every participant index).
inline constexpr int kFirstDomain = 1;
inline constexpr int kLastDomain = 230;

/// The directory of the lock files: $TMPDIR (or /tmp) /formation_dds_domains.
std::string DomainLockDirectory();

/// The lock of one domain, held while this object (or a child process that
/// inherited its descriptor: it is not close-on-exec, so the processes that
/// use the domain keep it) lives.
class DomainLock {
 public:
  DomainLock(DomainLock&& other) noexcept;
  DomainLock& operator=(DomainLock&& other) noexcept;
  DomainLock(const DomainLock&) = delete;
  DomainLock& operator=(const DomainLock&) = delete;
  ~DomainLock();

  int domain() const { return domain_; }
  int fd() const { return fd_; }

  /// Takes domain `domain`'s lock if nobody holds it. Throws
  /// std::system_error if the lock file cannot be made.
  static std::optional<DomainLock> TryTake(int domain);
  /// The first free domain from `first` to `last` (either direction, both
  /// included), locked; nothing if all are taken.
  static std::optional<DomainLock> TakeFree(int first = kFirstDomain, int last = kLastDomain);

 private:
  DomainLock(int domain, int fd) : domain_(domain), fd_(fd) {}
  int domain_ = -1;
  int fd_ = -1;
};

}  // namespace formation::launch
