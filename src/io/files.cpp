#include "tapdecay/io/files.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <string>

namespace tapdecay::io {
namespace fs = std::filesystem;

namespace {

std::string os_reason(int err) {
  return std::strerror(err);
}

// Closes a descriptor once, whatever happens in between.
struct Descriptor {
  int fd = -1;
  ~Descriptor() {
    if (fd >= 0) ::close(fd);
  }
  // close(2) reports write-back errors of some file systems (NFS): its result counts.
  int release() {
    const int r = ::close(fd);
    fd = -1;
    return r;
  }
};

constexpr std::string_view kPartSuffix = ".part";

// The folder a path lies in ("." for a bare name).
fs::path folder_of(const fs::path& file) {
  return file.parent_path().empty() ? fs::path(".") : file.parent_path();
}

}  // namespace

void throw_write_error(const fs::path& file, const std::string& what) {
  throw WriteError("cannot write '" + file.string() + "': " + what);
}

fs::path part_path(const fs::path& file) {
  static std::atomic<unsigned long> counter{0};
  return file.string() + "." + std::to_string(::getpid()) + "-" + std::to_string(counter++) +
         std::string(kPartSuffix);
}

bool is_part_file(const fs::path& file) {
  const std::string name = file.filename().string();
  return name.size() > kPartSuffix.size() &&
         name.compare(name.size() - kPartSuffix.size(), kPartSuffix.size(), kPartSuffix) == 0;
}

long part_writer(const fs::path& part) {
  if (!is_part_file(part)) return 0;
  // NAME.<pid>-<n>.part: the digits between the last '.' before the suffix and the '-'.
  std::string stem = part.filename().string();
  stem.resize(stem.size() - kPartSuffix.size());
  const auto dot = stem.rfind('.'), dash = stem.rfind('-');
  if (dot == std::string::npos || dash == std::string::npos || dash < dot + 2) return 0;
  const std::string pid = stem.substr(dot + 1, dash - dot - 1), n = stem.substr(dash + 1);
  const auto digits = [](const std::string& s) {
    return !s.empty() && s.size() < 12 && s.find_first_not_of("0123456789") == std::string::npos;
  };
  return digits(pid) && digits(n) ? std::stol(pid) : 0;
}

bool process_alive(long pid) {
  if (pid <= 0) return false;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

std::size_t remove_stale_parts(const fs::path& folder) {
  std::size_t removed = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(folder, ec)) {
    if (!e.is_regular_file(ec) || !is_part_file(e.path())) continue;
    const long pid = part_writer(e.path());
    if (pid == ::getpid() || process_alive(pid)) continue;
    if (fs::remove(e.path(), ec)) ++removed;
  }
  return removed;
}

void create_folder_of(const fs::path& file) {
  std::error_code ec;
  fs::create_directories(folder_of(file), ec);
  if (ec) throw_write_error(file, "cannot create its folder: " + ec.message());
}

void sync_file(const fs::path& file) {
  Descriptor d{::open(file.c_str(), O_RDONLY | O_CLOEXEC)};
  if (d.fd < 0) throw_write_error(file, "cannot open it to sync: " + os_reason(errno));
  if (::fsync(d.fd) != 0) throw_write_error(file, "fsync: " + os_reason(errno));
}

void sync_folder(const fs::path& folder) {
  Descriptor d{::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC)};
  // A folder that cannot be opened or synced (some file systems refuse): the rename stands, only
  // its durability across a crash is the file system's.
  if (d.fd >= 0) (void)::fsync(d.fd);
}

void commit_part(const fs::path& part, const fs::path& file) {
  sync_file(part);
  if (::rename(part.c_str(), file.c_str()) != 0)
    throw_write_error(file, "rename from '" + part.filename().string() + "': " + os_reason(errno));
  sync_folder(folder_of(file));
}

void write_text_atomically(const fs::path& file, std::string_view text) {
  create_folder_of(file);
  const fs::path part = part_path(file);
  std::error_code ec;
  try {
    Descriptor d{::open(part.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666)};
    if (d.fd < 0) throw_write_error(file, os_reason(errno));
    for (std::size_t done = 0; done < text.size();) {
      const ssize_t n = ::write(d.fd, text.data() + done, text.size() - done);
      if (n < 0 && errno == EINTR) continue;
      if (n < 0) throw_write_error(file, os_reason(errno));
      done += static_cast<std::size_t>(n);
    }
    if (::fsync(d.fd) != 0) throw_write_error(file, "fsync: " + os_reason(errno));
    if (d.release() != 0) throw_write_error(file, "close: " + os_reason(errno));
    if (::rename(part.c_str(), file.c_str()) != 0) throw_write_error(file, os_reason(errno));
    sync_folder(folder_of(file));
  } catch (...) {
    fs::remove(part, ec);
    throw;
  }
}

std::string fnv1a64_hex(std::string_view text) {
  std::uint64_t h = 14695981039346656037ull;  // the FNV-1a 64-bit offset basis and prime
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  static constexpr char kHex[] = "0123456789abcdef";
  std::string s(16, '0');
  for (int i = 15; i >= 0; --i, h >>= 4) s[static_cast<std::size_t>(i)] = kHex[h & 0xf];
  return s;
}

long lock_holder(const fs::path& folder) {
  Descriptor d{::open((folder / FolderLock::kFileName).c_str(), O_RDONLY | O_CLOEXEC)};
  if (d.fd < 0) return 0;
  char buf[32] = {};
  const ssize_t n = ::read(d.fd, buf, sizeof buf - 1);
  if (n <= 0) return 0;
  const long pid = std::strtol(buf, nullptr, 10);
  // A pid left by an earlier holder (the lock taken by a tool that writes none): not the holder.
  return process_alive(pid) ? pid : 0;
}

FolderLock::FolderLock(const fs::path& folder, bool wait,
                       const std::function<void(long pid)>& on_wait, Mode mode) {
  const fs::path file = folder / kFileName;
  const int how = mode == Mode::shared ? LOCK_SH : LOCK_EX;
  fd_ = ::open(file.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw_write_error(file, "cannot open the lock: " + os_reason(errno));
  if (::flock(fd_, how | LOCK_NB) != 0) {
    const int err = errno;
    if (err != EWOULDBLOCK) {
      ::close(fd_);
      throw_write_error(file, "cannot lock: " + os_reason(err));
    }
    const long holder = lock_holder(folder);
    if (!wait) {
      ::close(fd_);
      throw FolderBusy("folder '" + folder.string() + "' is in use by " +
                           (holder > 0 ? "process " + std::to_string(holder) : "another process") +
                           " (it holds " + file.filename().string() +
                           "); wait for it to finish (or use --wait), or write elsewhere",
                       holder);
    }
    if (on_wait) on_wait(holder);
    int r;
    while ((r = ::flock(fd_, how)) != 0 && errno == EINTR) {
    }
    if (r != 0) {
      const int e = errno;
      ::close(fd_);
      throw_write_error(file, "cannot lock: " + os_reason(e));
    }
  }
  // The holder's pid, for the message of the next one who tries.
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, pid.data(), pid.size(), 0) < 0) {
    // The lock holds without the pid; only a waiting process's message lacks it.
  }
}

FolderLock::~FolderLock() {
  if (fd_ >= 0) ::close(fd_);  // releases the flock
}

}  // namespace tapdecay::io
