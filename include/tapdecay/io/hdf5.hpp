// A thin RAII layer over the HDF5 C API: files, groups, attributes, 1D/2D datasets and extendible
// (chunked, appended) 1D datasets. Debian's libhdf5 is not built thread-safe, so every call here
// takes one process-wide lock; sweeps run many engines in threads and write through it.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <string>
#include <vector>

#include "tapdecay/io/files.hpp"

namespace tapdecay::io {

std::recursive_mutex& hdf5_mutex();

// Before HDF5's first use (each File calls it too): HDF5 registers no cleanup at exit(), which
// would flush a file whose write failed once more and crash the process (docs/output.md), every
// file being closed explicitly instead; and in each thread, HDF5's errors become exceptions, not
// stderr noise.
void hdf5_setup();

// A failed HDF5 call: what failed, and the system's reason where HDF5 saw one ("HDF5: append:
// File too large").
class Hdf5Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Handle {
 public:
  Handle() = default;
  Handle(hid_t id, herr_t (*close)(hid_t));
  ~Handle();
  Handle(Handle&& o) noexcept;
  Handle& operator=(Handle&& o) noexcept;
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  hid_t id() const { return id_; }
  // Gives the id up without closing it (the caller closes it and checks the result).
  hid_t release() {
    const hid_t id = id_;
    id_ = -1;
    return id;
  }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

class Group;

class Location {
 public:
  explicit Location(Handle h) : h_(std::move(h)) {}
  hid_t id() const { return h_.id(); }

  Group create_group(const std::string& name);
  Group open_group(const std::string& name) const;
  bool has(const std::string& name) const;

  void attr(const std::string& name, double v);
  void attr(const std::string& name, std::int64_t v);
  void attr(const std::string& name, const std::string& v);
  double attr_real(const std::string& name) const;
  std::int64_t attr_integer(const std::string& name) const;
  std::string attr_string(const std::string& name) const;
  bool has_attr(const std::string& name) const;

  void write(const std::string& name, const std::vector<double>& v);
  void write(const std::string& name, const std::vector<std::int64_t>& v);
  void write(const std::string& name, const std::vector<std::int32_t>& v);
  void write(const std::string& name, const std::vector<std::string>& v);
  void write_matrix(const std::string& name, std::size_t rows, std::size_t cols,
                    const std::vector<double>& row_major);
  // An n-dimensional dataset (row-major, last index fastest); write_matrix is its rank-2 case.
  void write_array(const std::string& name, const std::vector<std::size_t>& dims,
                   const std::vector<double>& row_major);
  std::vector<double> read_reals(const std::string& name) const;
  std::vector<std::int64_t> read_integers(const std::string& name) const;
  std::vector<std::string> read_strings(const std::string& name) const;

 protected:
  Handle& handle() { return h_; }

 private:
  Handle h_;
};

class Group : public Location {
 public:
  using Location::Location;
};

class File : public Location {
 public:
  enum class Mode { create, read, read_write };
  File(const std::filesystem::path& path, Mode mode);
  // Flushes and closes the file, checking both: a write that failed in HDF5's cache (a full disk)
  // shows here. Every group and dataset of the file must be closed before. Throws Hdf5Error.
  void close();
};

// The current time as ISO 8601 UTC ("2026-12-16T20:00:00Z"), for a file's created_utc.
std::string utc_now();

// Writes an HDF5 file atomically: `body(File&)` fills a part file of this process's own
// (part_path), which is closed with its result checked, opened again read-only, synced and renamed
// to FILE. On any failure nothing is left (the part file is removed): an HDF5 failure becomes a
// WriteError naming FILE and the reason, other errors go on as they are. Creates FILE's folder.
template <class Body>
void write_atomically(const std::filesystem::path& file, Body body) {
  create_folder_of(file);
  const std::filesystem::path part = part_path(file);
  std::error_code ec;
  try {
    {
      File f(part, File::Mode::create);
      body(f);
      f.close();
    }
    File(part, File::Mode::read).close();  // what a reader will open
    commit_part(part, file);
  } catch (const Hdf5Error& e) {
    std::filesystem::remove(part, ec);
    throw_write_error(file, e.what());
  } catch (...) {
    std::filesystem::remove(part, ec);
    throw;
  }
}

// A 1D dataset that grows by appending, written in chunks (the time series of a run).
template <class T>
class Appender {
 public:
  Appender(Location& where, const std::string& name, std::size_t chunk = 4096);
  void push(T v) {
    buffer_.push_back(v);
    if (buffer_.size() >= chunk_) flush();
  }
  void flush();
  std::size_t size() const { return written_ + buffer_.size(); }

 private:
  Handle dataset_;
  std::vector<T> buffer_;
  std::size_t chunk_, written_ = 0;
};

}  // namespace tapdecay::io
