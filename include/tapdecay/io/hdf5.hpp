// A thin RAII layer over the HDF5 C API: files, groups, attributes, 1D/2D datasets and extendible
// (chunked, appended) 1D datasets. Debian's libhdf5 is not built thread-safe, so every call here
// takes one process-wide lock; sweeps run many engines in threads and write through it.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

namespace tapdecay::io {

std::recursive_mutex& hdf5_mutex();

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
};

// The current time as ISO 8601 UTC ("2026-12-16T20:00:00Z"), for a file's created_utc.
std::string utc_now();

// Writes an HDF5 file atomically: `body(File&)` fills FILE.part, which is renamed to FILE when
// complete; on any failure nothing is left (the .part is removed) and the error goes on. Creates
// FILE's folder.
template <class Body>
void write_atomically(const std::filesystem::path& file, Body body) {
  std::filesystem::create_directories(file.parent_path().empty() ? std::filesystem::path(".")
                                                                 : file.parent_path());
  const std::filesystem::path part = file.string() + ".part";
  try {
    {
      File f(part, File::Mode::create);
      body(f);
    }
    std::filesystem::rename(part, file);
  } catch (...) {
    std::error_code ec;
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
