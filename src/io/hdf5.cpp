#include "tapdecay/io/hdf5.hpp"

#include <chrono>
#include <ctime>

#include <stdexcept>

namespace tapdecay::io {
namespace {

using Lock = std::lock_guard<std::recursive_mutex>;

// The reason HDF5 gives for the failure of the last call: the system's message where a read or
// write of the file failed ("error message = 'No space left on device'"), else the innermost
// description.
herr_t note_error(unsigned, const H5E_error2_t* e, void* data) {
  auto& found = *static_cast<std::pair<std::string, std::string>*>(data);
  const std::string desc = e && e->desc ? e->desc : "";
  const std::string tag = "error message = '";
  const auto at = desc.find(tag);
  if (at != std::string::npos && found.first.empty()) {
    const auto from = at + tag.size();
    found.first = desc.substr(from, desc.find('\'', from) - from);
  }
  if (found.second.empty()) found.second = desc;
  return 0;
}

std::string error_reason() {
  std::pair<std::string, std::string> found;  // the system's message, the innermost description
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, note_error, &found);
  return found.first.empty() ? found.second : found.first;
}

[[noreturn]] void fail(const std::string& what) {
  const std::string reason = error_reason();
  throw Hdf5Error("HDF5: " + what + (reason.empty() ? "" : ": " + reason));
}

hid_t check(hid_t id, const std::string& what) {
  if (id < 0) fail(what);
  return id;
}

template <class T>
hid_t mem_type();
template <>
hid_t mem_type<double>() {
  return H5T_NATIVE_DOUBLE;
}
template <>
hid_t mem_type<std::int64_t>() {
  return H5T_NATIVE_INT64;
}
template <>
hid_t mem_type<std::int32_t>() {
  return H5T_NATIVE_INT32;
}

template <class T>
void write_vector(hid_t loc, const std::string& name, const std::vector<T>& v) {
  Lock lock(hdf5_mutex());
  const hsize_t dims[1] = {v.size()};
  Handle space(check(H5Screate_simple(1, dims, nullptr), "dataspace"), H5Sclose);
  Handle ds(check(H5Dcreate2(loc, name.c_str(), mem_type<T>(), space.id(), H5P_DEFAULT, H5P_DEFAULT,
                             H5P_DEFAULT),
                  "create dataset " + name),
            H5Dclose);
  if (!v.empty())
    check(H5Dwrite(ds.id(), mem_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()),
          "write dataset " + name);
}

template <class T>
std::vector<T> read_vector(hid_t loc, const std::string& name) {
  Lock lock(hdf5_mutex());
  Handle ds(check(H5Dopen2(loc, name.c_str(), H5P_DEFAULT), "no dataset '" + name + "'"), H5Dclose);
  Handle space(check(H5Dget_space(ds.id()), "dataspace"), H5Sclose);
  const auto n = H5Sget_simple_extent_npoints(space.id());
  std::vector<T> v(static_cast<std::size_t>(n));
  if (n > 0)
    check(H5Dread(ds.id(), mem_type<T>(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()),
          "read dataset " + name);
  return v;
}

template <class T>
void write_attr(hid_t loc, const std::string& name, T v) {
  Lock lock(hdf5_mutex());
  if (H5Aexists(loc, name.c_str()) > 0) H5Adelete(loc, name.c_str());
  Handle space(check(H5Screate(H5S_SCALAR), "scalar space"), H5Sclose);
  Handle a(check(H5Acreate2(loc, name.c_str(), mem_type<T>(), space.id(), H5P_DEFAULT, H5P_DEFAULT),
                 "create attribute " + name),
           H5Aclose);
  check(H5Awrite(a.id(), mem_type<T>(), &v), "write attribute " + name);
}

template <class T>
T read_attr(hid_t loc, const std::string& name) {
  Lock lock(hdf5_mutex());
  Handle a(check(H5Aopen(loc, name.c_str(), H5P_DEFAULT), "no attribute '" + name + "'"), H5Aclose);
  T v{};
  check(H5Aread(a.id(), mem_type<T>(), &v), "read attribute " + name);
  return v;
}

Handle vlen_string_type() {
  Handle t(check(H5Tcopy(H5T_C_S1), "string type"), H5Tclose);
  H5Tset_size(t.id(), H5T_VARIABLE);
  H5Tset_cset(t.id(), H5T_CSET_UTF8);
  return t;
}

}  // namespace

std::recursive_mutex& hdf5_mutex() {
  static std::recursive_mutex m;
  return m;
}

Handle::Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
// A dataset's close writes its cached data and may fail (a full disk); a destructor cannot throw,
// so the reason waits here for File::close (each file is written by one thread).
thread_local std::string failed_close;

Handle::~Handle() {
  if (id_ >= 0 && close_) {
    Lock lock(hdf5_mutex());
    if (close_(id_) < 0 && failed_close.empty()) failed_close = error_reason();
  }
}
Handle::Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) {
  o.id_ = -1;
}
Handle& Handle::operator=(Handle&& o) noexcept {
  if (this != &o) {
    if (id_ >= 0 && close_) {
      Lock lock(hdf5_mutex());
      close_(id_);
    }
    id_ = o.id_;
    close_ = o.close_;
    o.id_ = -1;
  }
  return *this;
}

void hdf5_setup() {
  static std::once_flag once;
  std::call_once(once, [] {
    Lock lock(hdf5_mutex());
    H5dont_atexit();
  });
  // HDF5 keeps its error settings per thread (sweeps write from several).
  thread_local bool quiet = false;
  if (!quiet) {
    Lock lock(hdf5_mutex());
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    quiet = true;
  }
}

File::File(const std::filesystem::path& path, Mode mode)
    : Location([&] {
        hdf5_setup();
        Lock lock(hdf5_mutex());
        if (mode == Mode::create) failed_close.clear();
        hid_t id = mode == Mode::create
                       ? H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT)
                       : H5Fopen(path.c_str(), mode == Mode::read ? H5F_ACC_RDONLY : H5F_ACC_RDWR,
                                 H5P_DEFAULT);
        return Handle(check(id, "cannot open '" + path.string() + "'"), H5Fclose);
      }()) {}

void File::close() {
  Lock lock(hdf5_mutex());
  if (id() < 0) return;
  // A write that failed while a dataset was closed leaves that dataset open: the flush retries it
  // and reports the reason.
  std::string failed;
  if (H5Fflush(id(), H5F_SCOPE_LOCAL) < 0) failed = "flush: " + error_reason();
  constexpr unsigned kObjects = H5F_OBJ_DATASET | H5F_OBJ_GROUP | H5F_OBJ_DATATYPE | H5F_OBJ_ATTR;
  if (failed.empty() && H5Fget_obj_count(id(), kObjects | H5F_OBJ_LOCAL) > 0) {
    failed = failed_close.empty() ? "objects still open at close" : "close: ";
    failed += failed_close;
  }
  failed_close.clear();
  const hid_t file = handle().release();
  if (H5Fclose(file) < 0 && failed.empty()) failed = "close: " + error_reason();
  if (!failed.empty()) throw Hdf5Error("HDF5: " + failed);
}

Group Location::create_group(const std::string& name) {
  Lock lock(hdf5_mutex());
  return Group(Handle(check(H5Gcreate2(id(), name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT),
                            "create group " + name),
                      H5Gclose));
}
Group Location::open_group(const std::string& name) const {
  Lock lock(hdf5_mutex());
  return Group(Handle(check(H5Gopen2(id(), name.c_str(), H5P_DEFAULT), "no group '" + name + "'"),
                      H5Gclose));
}
bool Location::has(const std::string& name) const {
  Lock lock(hdf5_mutex());
  return H5Lexists(id(), name.c_str(), H5P_DEFAULT) > 0;
}
bool Location::has_attr(const std::string& name) const {
  Lock lock(hdf5_mutex());
  return H5Aexists(id(), name.c_str()) > 0;
}

void Location::attr(const std::string& name, double v) {
  write_attr(id(), name, v);
}
void Location::attr(const std::string& name, std::int64_t v) {
  write_attr(id(), name, v);
}
void Location::attr(const std::string& name, const std::string& v) {
  Lock lock(hdf5_mutex());
  if (H5Aexists(id(), name.c_str()) > 0) H5Adelete(id(), name.c_str());
  Handle t = vlen_string_type();
  Handle space(check(H5Screate(H5S_SCALAR), "scalar space"), H5Sclose);
  Handle a(check(H5Acreate2(id(), name.c_str(), t.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT),
                 "create attribute " + name),
           H5Aclose);
  const char* p = v.c_str();
  check(H5Awrite(a.id(), t.id(), &p), "write attribute " + name);
}
double Location::attr_real(const std::string& name) const {
  return read_attr<double>(id(), name);
}
std::int64_t Location::attr_integer(const std::string& name) const {
  return read_attr<std::int64_t>(id(), name);
}
std::string Location::attr_string(const std::string& name) const {
  Lock lock(hdf5_mutex());
  Handle a(check(H5Aopen(id(), name.c_str(), H5P_DEFAULT), "no attribute '" + name + "'"),
           H5Aclose);
  Handle t = vlen_string_type();
  char* p = nullptr;
  check(H5Aread(a.id(), t.id(), &p), "read attribute " + name);
  std::string s = p ? p : "";
  if (p) H5free_memory(p);
  return s;
}

void Location::write(const std::string& name, const std::vector<double>& v) {
  write_vector(id(), name, v);
}
void Location::write(const std::string& name, const std::vector<std::int64_t>& v) {
  write_vector(id(), name, v);
}
void Location::write(const std::string& name, const std::vector<std::int32_t>& v) {
  write_vector(id(), name, v);
}
void Location::write(const std::string& name, const std::vector<std::string>& v) {
  Lock lock(hdf5_mutex());
  Handle t = vlen_string_type();
  const hsize_t dims[1] = {v.size()};
  Handle space(check(H5Screate_simple(1, dims, nullptr), "dataspace"), H5Sclose);
  Handle ds(check(H5Dcreate2(id(), name.c_str(), t.id(), space.id(), H5P_DEFAULT, H5P_DEFAULT,
                             H5P_DEFAULT),
                  "create dataset " + name),
            H5Dclose);
  std::vector<const char*> ptrs;
  for (const auto& s : v) ptrs.push_back(s.c_str());
  if (!v.empty())
    check(H5Dwrite(ds.id(), t.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()), "write " + name);
}
void Location::write_matrix(const std::string& name, std::size_t rows, std::size_t cols,
                            const std::vector<double>& row_major) {
  write_array(name, {rows, cols}, row_major);
}
void Location::write_array(const std::string& name, const std::vector<std::size_t>& dims,
                           const std::vector<double>& row_major) {
  std::size_t n = 1;
  for (std::size_t d : dims) n *= d;
  if (n != row_major.size() && !row_major.empty())
    throw std::runtime_error("HDF5: dataset " + name + " holds " +
                             std::to_string(row_major.size()) + " values, its shape " +
                             std::to_string(n));
  Lock lock(hdf5_mutex());
  const std::vector<hsize_t> hd(dims.begin(), dims.end());
  Handle space(
      check(H5Screate_simple(static_cast<int>(hd.size()), hd.data(), nullptr), "dataspace"),
      H5Sclose);
  Handle ds(check(H5Dcreate2(id(), name.c_str(), H5T_NATIVE_DOUBLE, space.id(), H5P_DEFAULT,
                             H5P_DEFAULT, H5P_DEFAULT),
                  "create dataset " + name),
            H5Dclose);
  if (!row_major.empty())
    check(H5Dwrite(ds.id(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, row_major.data()),
          "write " + name);
}
std::vector<double> Location::read_reals(const std::string& name) const {
  return read_vector<double>(id(), name);
}
std::vector<std::int64_t> Location::read_integers(const std::string& name) const {
  return read_vector<std::int64_t>(id(), name);
}
std::vector<std::string> Location::read_strings(const std::string& name) const {
  Lock lock(hdf5_mutex());
  Handle ds(check(H5Dopen2(id(), name.c_str(), H5P_DEFAULT), "no dataset '" + name + "'"),
            H5Dclose);
  Handle space(check(H5Dget_space(ds.id()), "dataspace"), H5Sclose);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.id()));
  Handle t = vlen_string_type();
  std::vector<char*> ptrs(n, nullptr);
  if (n)
    check(H5Dread(ds.id(), t.id(), H5S_ALL, H5S_ALL, H5P_DEFAULT, ptrs.data()), "read " + name);
  std::vector<std::string> out;
  for (char* p : ptrs) {
    out.emplace_back(p ? p : "");
    if (p) H5free_memory(p);
  }
  return out;
}

template <class T>
Appender<T>::Appender(Location& where, const std::string& name, std::size_t chunk) : chunk_(chunk) {
  Lock lock(hdf5_mutex());
  const hsize_t dims[1] = {0}, maxdims[1] = {H5S_UNLIMITED}, chunk_dims[1] = {chunk};
  Handle space(check(H5Screate_simple(1, dims, maxdims), "dataspace"), H5Sclose);
  Handle props(check(H5Pcreate(H5P_DATASET_CREATE), "props"), H5Pclose);
  H5Pset_chunk(props.id(), 1, chunk_dims);
  H5Pset_deflate(props.id(), 4);
  dataset_ = Handle(check(H5Dcreate2(where.id(), name.c_str(), mem_type<T>(), space.id(),
                                     H5P_DEFAULT, props.id(), H5P_DEFAULT),
                          "create dataset " + name),
                    H5Dclose);
  buffer_.reserve(chunk);
}

template <class T>
void Appender<T>::flush() {
  if (buffer_.empty()) return;
  Lock lock(hdf5_mutex());
  const hsize_t new_size[1] = {written_ + buffer_.size()};
  check(H5Dset_extent(dataset_.id(), new_size), "extend dataset");
  Handle file_space(check(H5Dget_space(dataset_.id()), "dataspace"), H5Sclose);
  const hsize_t start[1] = {written_}, count[1] = {buffer_.size()};
  H5Sselect_hyperslab(file_space.id(), H5S_SELECT_SET, start, nullptr, count, nullptr);
  Handle mem_space(check(H5Screate_simple(1, count, nullptr), "dataspace"), H5Sclose);
  check(H5Dwrite(dataset_.id(), mem_type<T>(), mem_space.id(), file_space.id(), H5P_DEFAULT,
                 buffer_.data()),
        "append");
  written_ += buffer_.size();
  buffer_.clear();
}

template class Appender<double>;
template class Appender<std::int32_t>;

std::string utc_now() {
  const auto t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&t));
  return buf;
}

}  // namespace tapdecay::io
