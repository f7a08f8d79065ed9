// Output files that are complete or absent (docs/output.md, "Files are complete or absent"): each
// is written to a part file of its own beside it (FILE.<pid>-<n>.part), synced, checked and
// renamed; a folder lock keeps a second sweep out of a folder in use; a content hash of a case.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace tapdecay::io {

// An output file could not be written: the message names the file and the system's reason
// ("No space left on device", "File too large").
class WriteError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// "cannot write 'FILE': WHAT".
[[noreturn]] void throw_write_error(const std::filesystem::path& file, const std::string& what);

// The part file this process writes FILE to: FILE.<pid>-<n>.part, unique to the process (pid) and
// to the call (n), so that two processes or threads never share one.
std::filesystem::path part_path(const std::filesystem::path& file);
// The pid of a part file's writer, from its name; 0 for a name without one (FILE.part, written by
// versions before the pid was added) or for a file that is not a part file.
long part_writer(const std::filesystem::path& part);
bool is_part_file(const std::filesystem::path& file);
// Whether a process of this pid exists (it may belong to another user).
bool process_alive(long pid);
// Removes the part files directly in `folder` whose writer is no longer alive (those without a pid
// too: the caller holds the folder's lock, so no writer of this version is among them). Returns
// how many were removed.
std::size_t remove_stale_parts(const std::filesystem::path& folder);

// Creates the folder `file` is to be written in; throws WriteError.
void create_folder_of(const std::filesystem::path& file);
// fsync of a file's data, and of a folder (so that a rename in it survives a crash).
void sync_file(const std::filesystem::path& file);
void sync_folder(const std::filesystem::path& folder);
// The last step of an atomic write: syncs `part`, renames it to `file` and syncs the folder.
void commit_part(const std::filesystem::path& part, const std::filesystem::path& file);

// Writes `text` to `file` atomically (a part file, synced, renamed); creates the folder. Throws
// WriteError naming the file and the reason; nothing is left then.
void write_text_atomically(const std::filesystem::path& file, std::string_view text);

// FNV-1a, 64 bits, as 16 hex digits: a stable content hash (not cryptographic).
std::string fnv1a64_hex(std::string_view text);

// An advisory lock on a folder (flock of FOLDER/.tapdecay.lock, which holds the holder's pid). The
// kernel releases it when the process ends, however it ends, so no stale lock survives a kill -9.
class FolderLock {
 public:
  static constexpr std::string_view kFileName = ".tapdecay.lock";
  // exclusive: one holder (a sweep, a merge); shared: any number of holders at once, and no
  // exclusive one (the shards of a sweep writing into one folder).
  enum class Mode { exclusive, shared };
  // Takes the lock. Held by another process: with `wait`, calls on_wait(pid) once and blocks until
  // it is free; without, throws FolderBusy naming the folder and the holder's pid.
  FolderLock(const std::filesystem::path& folder, bool wait,
             const std::function<void(long pid)>& on_wait = {}, Mode mode = Mode::exclusive);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

// A folder locked by another process.
class FolderBusy : public std::runtime_error {
 public:
  FolderBusy(const std::string& what, long holder) : std::runtime_error(what), holder_(holder) {}
  long holder() const { return holder_; }

 private:
  long holder_;
};

// The pid written in a folder's lock file, if that process is alive (else 0).
long lock_holder(const std::filesystem::path& folder);

}  // namespace tapdecay::io
