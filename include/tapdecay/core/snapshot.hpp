// The state of a run between two steps of the tap, by name: what the protocol (protocol.hpp), the
// engines and their scenes save for a checkpoint and read back on resume. Plain named vectors of
// doubles and 64-bit integers, so that the engines need no file format; app/checkpoint.hpp writes
// them to HDF5 bit for bit. Only called at checkpoints, never per step.
#pragma once

#include <concepts>
#include <cstdint>
#include <map>
#include <string>
#include <type_traits>
#include <vector>

#include "tapdecay/core/error.hpp"

namespace tapdecay::core {

struct Snapshot {
  std::map<std::string, std::vector<double>> reals;
  std::map<std::string, std::vector<std::int64_t>> integers;

  // A scalar (double, an integer type, bool) or a vector of them under `key`.
  template <class T>
  void put(const std::string& key, const T& v) {
    if constexpr (std::is_floating_point_v<T>) {
      reals[key] = {static_cast<double>(v)};
    } else if constexpr (std::is_integral_v<T>) {
      integers[key] = {static_cast<std::int64_t>(v)};
    } else if constexpr (std::is_same_v<typename T::value_type, double>) {
      reals[key] = v;
    } else {
      integers[key].assign(v.begin(), v.end());
    }
  }

  // Reads back what put() stored; throws InputError if the key is missing or a scalar's size is
  // wrong (a checkpoint of another engine or an older format).
  template <class T>
  void get(const std::string& key, T& v) const {
    if constexpr (std::is_floating_point_v<T>) {
      v = static_cast<T>(scalar(reals, key));
    } else if constexpr (std::is_integral_v<T>) {
      v = static_cast<T>(scalar(integers, key));
    } else if constexpr (std::is_same_v<typename T::value_type, double>) {
      v = vector(reals, key);
    } else {
      const auto& a = vector(integers, key);
      v.assign(a.size(), typename T::value_type{});
      for (std::size_t i = 0; i < a.size(); ++i) v[i] = static_cast<typename T::value_type>(a[i]);
    }
  }
  bool has(const std::string& key) const { return reals.count(key) || integers.count(key); }

 private:
  template <class M>
  static const typename M::mapped_type& vector(const M& m, const std::string& key) {
    const auto it = m.find(key);
    if (it == m.end())
      throw InputError({"checkpoint: no state '" + key +
                        "' (a checkpoint of another engine, scene or version)"});
    return it->second;
  }
  template <class M>
  static typename M::mapped_type::value_type scalar(const M& m, const std::string& key) {
    const auto& v = vector(m, key);
    if (v.size() != 1) throw InputError({"checkpoint: state '" + key + "' is not a single value"});
    return v[0];
  }
};

}  // namespace tapdecay::core
