// The HDF5 layer (include/tapdecay/io/hdf5.hpp): what is written reads back exactly, errors name
// what is missing, appended datasets survive chunk boundaries, and writers in several threads
// (serialised through hdf5_mutex) do not corrupt each other.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <mutex>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "tapdecay/io/hdf5.hpp"

namespace tapdecay::io {
namespace {

namespace fs = std::filesystem;

class Hdf5 : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = fs::temp_directory_path() /
           ("tapdecay_io_test_" + std::to_string(rd()) + "_" + std::to_string(rd()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  fs::path path(const std::string& name) const { return dir_ / name; }

  fs::path dir_;
};

::testing::AssertionResult throws_naming(const std::function<void()>& f, const std::string& name) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    if (std::string(e.what()).find(name) != std::string::npos) return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure()
           << "message '" << e.what() << "' does not name '" << name << "'";
  }
  return ::testing::AssertionFailure() << "no std::runtime_error";
}

// The dimensions of a dataset, from the C API.
std::vector<hsize_t> dims_of(const Location& loc, const std::string& name) {
  std::lock_guard<std::recursive_mutex> lock(hdf5_mutex());
  const hid_t ds = H5Dopen2(loc.id(), name.c_str(), H5P_DEFAULT);
  EXPECT_GE(ds, 0) << name;
  if (ds < 0) return {};
  const hid_t space = H5Dget_space(ds);
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(static_cast<std::size_t>(std::max(rank, 0)));
  H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  H5Sclose(space);
  H5Dclose(ds);
  return dims;
}

// The chunk size and maximum extent of a 1D dataset.
void chunking_of(const Location& loc, const std::string& name, hsize_t& chunk, hsize_t& maxdim) {
  std::lock_guard<std::recursive_mutex> lock(hdf5_mutex());
  const hid_t ds = H5Dopen2(loc.id(), name.c_str(), H5P_DEFAULT);
  ASSERT_GE(ds, 0);
  const hid_t plist = H5Dget_create_plist(ds);
  chunk = 0;
  EXPECT_EQ(H5Pget_layout(plist), H5D_CHUNKED);
  EXPECT_EQ(H5Pget_chunk(plist, 1, &chunk), 1);
  const hid_t space = H5Dget_space(ds);
  hsize_t dim = 0;
  H5Sget_simple_extent_dims(space, &dim, &maxdim);
  H5Sclose(space);
  H5Pclose(plist);
  H5Dclose(ds);
}

TEST_F(Hdf5, AttributesRoundTrip) {
  const double tiny = std::numeric_limits<double>::denorm_min();
  const std::string text = "tau_r = 0.1 s; \"quoted\", tab\t, newline\n, UTF-8: \xce\xb5 = 0.9";
  {
    File f(path("a.h5"), File::Mode::create);
    f.attr("real", 0.1);
    f.attr("tiny", tiny);
    f.attr("inf", std::numeric_limits<double>::infinity());
    f.attr("nan", std::nan(""));
    f.attr("int", std::int64_t{-7});
    f.attr("int_max", std::numeric_limits<std::int64_t>::max());
    f.attr("int_min", std::numeric_limits<std::int64_t>::min());
    f.attr("text", text);
    f.attr("empty", std::string());
    // Overwriting replaces, also with another type.
    f.attr("replaced", 1.0);
    f.attr("replaced", 2.5);
    f.attr("retyped", 1.0);
    f.attr("retyped", std::string("now a string"));
    Group g = f.create_group("summary");
    g.attr("n", std::int64_t{3});
    g.attr("status", std::string("at_rest"));
  }
  File f(path("a.h5"), File::Mode::read);
  EXPECT_EQ(f.attr_real("real"), 0.1);
  EXPECT_EQ(f.attr_real("tiny"), tiny);
  EXPECT_EQ(f.attr_real("inf"), std::numeric_limits<double>::infinity());
  EXPECT_TRUE(std::isnan(f.attr_real("nan")));
  EXPECT_EQ(f.attr_integer("int"), -7);
  EXPECT_EQ(f.attr_integer("int_max"), std::numeric_limits<std::int64_t>::max());
  EXPECT_EQ(f.attr_integer("int_min"), std::numeric_limits<std::int64_t>::min());
  EXPECT_EQ(f.attr_string("text"), text);
  EXPECT_EQ(f.attr_string("empty"), "");
  EXPECT_EQ(f.attr_real("replaced"), 2.5);
  EXPECT_EQ(f.attr_string("retyped"), "now a string");
  EXPECT_TRUE(f.has_attr("real"));
  EXPECT_FALSE(f.has_attr("absent"));
  EXPECT_TRUE(f.has("summary"));
  EXPECT_FALSE(f.has("absent"));
  Group g = f.open_group("summary");
  EXPECT_EQ(g.attr_integer("n"), 3);
  EXPECT_EQ(g.attr_string("status"), "at_rest");
  EXPECT_FALSE(g.has_attr("real"));  // attributes belong to their object
}

TEST_F(Hdf5, DatasetsRoundTrip) {
  const std::vector<double> reals{
      0.0, -1.5, 1e-300, 1e300, std::numeric_limits<double>::infinity(), 0.1 + 0.2};
  const std::vector<std::int64_t> i64{0, -1, std::numeric_limits<std::int64_t>::max(),
                                      std::numeric_limits<std::int64_t>::min(), 42};
  const std::vector<std::int32_t> i32{0, -1, std::numeric_limits<std::int32_t>::max(),
                                      std::numeric_limits<std::int32_t>::min(), 7};
  const std::vector<std::string> strings{"at_rest", "", "failed: particle 0 at t = 0.1 s",
                                         std::string(5000, 'x'), "\xce\xb5"};
  {
    File f(path("d.h5"), File::Mode::create);
    f.write("reals", reals);
    f.write("i64", i64);
    f.write("i32", i32);
    f.write("strings", strings);
    f.write("empty_reals", std::vector<double>{});
    f.write("empty_ints", std::vector<std::int64_t>{});
    f.write("empty_strings", std::vector<std::string>{});
    Group g = f.create_group("series");
    Group sub = g.create_group("inner");
    sub.write("x", std::vector<double>{1.0, 2.0});
  }
  File f(path("d.h5"), File::Mode::read);
  EXPECT_EQ(f.read_reals("reals"), reals);
  EXPECT_EQ(f.read_integers("i64"), i64);
  // int32 datasets are read through the int64 reader (HDF5 converts).
  const auto back32 = f.read_integers("i32");
  ASSERT_EQ(back32.size(), i32.size());
  for (std::size_t i = 0; i < i32.size(); ++i) EXPECT_EQ(back32[i], std::int64_t{i32[i]});
  EXPECT_EQ(f.read_strings("strings"), strings);
  EXPECT_TRUE(f.read_reals("empty_reals").empty());
  EXPECT_TRUE(f.read_integers("empty_ints").empty());
  EXPECT_TRUE(f.read_strings("empty_strings").empty());
  EXPECT_EQ(dims_of(f, "reals"), (std::vector<hsize_t>{reals.size()}));
  EXPECT_EQ(f.open_group("series").open_group("inner").read_reals("x"),
            (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(f.read_reals("series/inner/x"), (std::vector<double>{1.0, 2.0}));
  EXPECT_TRUE(f.has("series/inner/x"));
}

TEST_F(Hdf5, WriteMatrixHasRowsByColumnsInRowMajorOrder) {
  const std::size_t rows = 3, cols = 4;
  std::vector<double> m;
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < cols; ++c)
      m.push_back(10.0 * static_cast<double>(r) + static_cast<double>(c));
  {
    File f(path("m.h5"), File::Mode::create);
    f.write_matrix("z", rows, cols, m);
    f.write_matrix("none", 0, 5, {});
  }
  File f(path("m.h5"), File::Mode::read);
  EXPECT_EQ(dims_of(f, "z"), (std::vector<hsize_t>{rows, cols}));
  EXPECT_EQ(f.read_reals("z"), m);  // row-major: row 0 first
  EXPECT_EQ(dims_of(f, "none"), (std::vector<hsize_t>{0, 5}));
  EXPECT_TRUE(f.read_reals("none").empty());
}

TEST_F(Hdf5, AppenderAcrossChunksReadsBackExactly) {
  const std::size_t n = 10007, chunk = 4096;
  std::vector<double> want;
  std::vector<std::int32_t> want_i;
  {
    File f(path("s.h5"), File::Mode::create);
    Group s = f.create_group("series");
    Appender<double> a(s, "time", chunk);
    Appender<std::int32_t> b(s, "contacts", chunk);
    Appender<double> exact(s, "exact", 8);
    Appender<double> none(s, "none", chunk);
    for (std::size_t i = 0; i < n; ++i) {
      const double x = std::sin(static_cast<double>(i)) * 1e-3 + static_cast<double>(i);
      const auto k = static_cast<std::int32_t>(i % 7) - 3;
      want.push_back(x);
      want_i.push_back(k);
      a.push(x);
      b.push(k);
      EXPECT_EQ(a.size(), i + 1);
    }
    for (int i = 0; i < 16; ++i) exact.push(double(i));  // exactly two chunks, nothing left over
    EXPECT_EQ(a.size(), n);
    a.flush();
    b.flush();
    exact.flush();
    none.flush();
    EXPECT_EQ(a.size(), n);
    a.flush();  // a second flush adds nothing
    EXPECT_EQ(a.size(), n);
  }
  File f(path("s.h5"), File::Mode::read);
  Group s = f.open_group("series");
  EXPECT_EQ(s.read_reals("time"), want);
  const auto back = s.read_integers("contacts");
  ASSERT_EQ(back.size(), n);
  for (std::size_t i = 0; i < n; ++i) ASSERT_EQ(back[i], std::int64_t{want_i[i]}) << i;
  EXPECT_EQ(s.read_reals("exact").size(), 16u);
  EXPECT_EQ(s.read_reals("exact").back(), 15.0);
  EXPECT_TRUE(s.read_reals("none").empty());
  hsize_t chunk_size = 0, maxdim = 0;
  chunking_of(s, "time", chunk_size, maxdim);
  EXPECT_EQ(chunk_size, chunk);
  EXPECT_EQ(maxdim, H5S_UNLIMITED);
}

TEST_F(Hdf5, MissingThingsThrowNamingThem) {
  {
    File f(path("x.h5"), File::Mode::create);
    f.write("present", std::vector<double>{1.0});
    f.attr("here", 1.0);
  }
  File f(path("x.h5"), File::Mode::read);
  EXPECT_TRUE(throws_naming([&] { (void)f.read_reals("tau_r_missing"); }, "tau_r_missing"));
  EXPECT_TRUE(throws_naming([&] { (void)f.read_integers("steps_missing"); }, "steps_missing"));
  EXPECT_TRUE(throws_naming([&] { (void)f.read_strings("status_missing"); }, "status_missing"));
  EXPECT_TRUE(throws_naming([&] { (void)f.attr_real("attr_missing"); }, "attr_missing"));
  EXPECT_TRUE(throws_naming([&] { (void)f.attr_integer("int_attr_missing"); }, "int_attr_missing"));
  EXPECT_TRUE(throws_naming([&] { (void)f.attr_string("str_attr_missing"); }, "str_attr_missing"));
  EXPECT_TRUE(throws_naming([&] { (void)f.open_group("group_missing"); }, "group_missing"));
  const auto nofile = path("no_such_file.h5");
  EXPECT_TRUE(throws_naming([&] { File g(nofile, File::Mode::read); }, nofile.string()));
  EXPECT_FALSE(fs::exists(nofile));
  // Writing into a read-only file fails with an exception, not a crash.
  EXPECT_THROW(f.write("new", std::vector<double>{1.0}), std::runtime_error);
  EXPECT_EQ(f.read_reals("present"), (std::vector<double>{1.0}));
}

TEST_F(Hdf5, CreateTruncatesAndReadWriteAppends) {
  {
    File f(path("t.h5"), File::Mode::create);
    f.write("old", std::vector<double>{1.0});
  }
  {
    File f(path("t.h5"), File::Mode::read_write);
    EXPECT_TRUE(f.has("old"));
    f.write("new", std::vector<double>{2.0});
    f.attr("added", std::int64_t{5});
  }
  {
    File f(path("t.h5"), File::Mode::read);
    EXPECT_EQ(f.read_reals("old"), (std::vector<double>{1.0}));
    EXPECT_EQ(f.read_reals("new"), (std::vector<double>{2.0}));
    EXPECT_EQ(f.attr_integer("added"), 5);
  }
  {
    File f(path("t.h5"), File::Mode::create);
    EXPECT_FALSE(f.has("old"));
  }
}

TEST_F(Hdf5, ConcurrentWritersToDifferentFiles) {
  constexpr int kThreads = 4;
  constexpr std::size_t kSamples = 20000;
  auto value = [](int t, std::size_t i) { return 1000.0 * t + static_cast<double>(i) * 0.5; };
  std::vector<std::string> errors(kThreads);
  std::vector<std::thread> pool;
  for (int t = 0; t < kThreads; ++t)
    pool.emplace_back([&, t] {
      try {
        File f(path("w" + std::to_string(t) + ".h5"), File::Mode::create);
        f.attr("thread", std::int64_t{t});
        f.attr("name", "writer " + std::to_string(t));
        Group s = f.create_group("series");
        Appender<double> a(s, "x", 1024);
        Appender<std::int32_t> b(s, "k", 1000);
        std::vector<double> direct;
        for (std::size_t i = 0; i < kSamples; ++i) {
          a.push(value(t, i));
          b.push(static_cast<std::int32_t>(i) * (t + 1));
          if (i % 100 == 0) direct.push_back(value(t, i));
        }
        a.flush();
        b.flush();
        f.write("direct", direct);
        f.write("labels", std::vector<std::string>(50, "thread " + std::to_string(t)));
        f.write_matrix("m", 2, 3, std::vector<double>(6, double(t)));
      } catch (const std::exception& e) {
        errors[static_cast<std::size_t>(t)] = e.what();
      }
    });
  for (auto& th : pool) th.join();
  for (int t = 0; t < kThreads; ++t) {
    ASSERT_EQ(errors[static_cast<std::size_t>(t)], "") << "thread " << t;
    File f(path("w" + std::to_string(t) + ".h5"), File::Mode::read);
    EXPECT_EQ(f.attr_integer("thread"), t);
    EXPECT_EQ(f.attr_string("name"), "writer " + std::to_string(t));
    const auto x = f.read_reals("series/x");
    const auto k = f.read_integers("series/k");
    ASSERT_EQ(x.size(), kSamples);
    ASSERT_EQ(k.size(), kSamples);
    for (std::size_t i = 0; i < kSamples; ++i) {
      ASSERT_EQ(x[i], value(t, i)) << "thread " << t << " sample " << i;
      ASSERT_EQ(k[i], static_cast<std::int64_t>(i) * (t + 1)) << "thread " << t << " sample " << i;
    }
    EXPECT_EQ(f.read_reals("direct").size(), kSamples / 100);
    EXPECT_EQ(f.read_strings("labels"),
              std::vector<std::string>(50, "thread " + std::to_string(t)));
    EXPECT_EQ(dims_of(f, "m"), (std::vector<hsize_t>{2, 3}));
  }
}

TEST_F(Hdf5, ConcurrentReaders) {
  std::vector<double> want(5000);
  for (std::size_t i = 0; i < want.size(); ++i) want[i] = static_cast<double>(i) / 3.0;
  {
    File f(path("r.h5"), File::Mode::create);
    f.write("x", want);
    f.attr("s", std::string("shared"));
  }
  std::vector<int> ok(4, 0);
  std::vector<std::thread> pool;
  for (std::size_t t = 0; t < 4; ++t)
    pool.emplace_back([&, t] {
      try {
        for (int rep = 0; rep < 20; ++rep) {
          File f(path("r.h5"), File::Mode::read);
          if (f.read_reals("x") == want && f.attr_string("s") == "shared") ++ok[t];
        }
      } catch (const std::exception&) {
      }
    });
  for (auto& th : pool) th.join();
  EXPECT_EQ(ok, (std::vector<int>(4, 20)));
}

}  // namespace
}  // namespace tapdecay::io
