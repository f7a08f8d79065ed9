// Files complete or absent (include/tapdecay/io/files.hpp, io::write_atomically): a write that
// fails (an exception in the body, a file-size limit reached in HDF5's cache or in a text file)
// leaves nothing and names the file and the reason; part files carry their writer's pid and only
// dead writers' are removed; the folder lock keeps a second holder out; the content hash is FNV-1a.
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "tapdecay/io/files.hpp"
#include "tapdecay/io/hdf5.hpp"

namespace tapdecay::io {
namespace {

namespace fs = std::filesystem;

class Files : public ::testing::Test {
 protected:
  void SetUp() override {
    std::random_device rd;
    dir_ = fs::temp_directory_path() /
           ("tapdecay_files_test_" + std::to_string(rd()) + "_" + std::to_string(rd()));
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  // Every file under the test folder, by name.
  std::vector<std::string> names() const {
    std::vector<std::string> out;
    for (const auto& e : fs::recursive_directory_iterator(dir_))
      out.push_back(fs::relative(e.path(), dir_).string());
    std::sort(out.begin(), out.end());
    return out;
  }
  fs::path dir_;
};

// A file-size limit (RLIMIT_FSIZE, as `ulimit -f`) for this process while in scope; writes past it
// fail with EFBIG (SIGXFSZ ignored, as the CLI does), the way a full disk fails them.
class FileSizeLimit {
 public:
  explicit FileSizeLimit(rlim_t bytes) {
    old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
    getrlimit(RLIMIT_FSIZE, &old_);
    rlimit lim = old_;
    lim.rlim_cur = bytes;
    setrlimit(RLIMIT_FSIZE, &lim);
  }
  ~FileSizeLimit() {
    setrlimit(RLIMIT_FSIZE, &old_);
    std::signal(SIGXFSZ, old_handler_);
  }

 private:
  rlimit old_{};
  void (*old_handler_)(int) = nullptr;
};

::testing::AssertionResult names_file_and(const std::function<void()>& f, const fs::path& file,
                                          const std::string& reason) {
  try {
    f();
  } catch (const WriteError& e) {
    const std::string what = e.what();
    if (what.find(file.string()) != std::string::npos && what.find(reason) != std::string::npos)
      return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure() << "message '" << what << "'";
  }
  return ::testing::AssertionFailure() << "no WriteError";
}

// Values that do not compress (the appended datasets are deflated): 8 bytes each in the file.
std::vector<double> noise(std::size_t n) {
  std::mt19937_64 gen(42);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<double> v(n);
  for (double& x : v) x = u(gen);
  return v;
}

std::vector<double> ramp(std::size_t n) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = 0.5 * static_cast<double>(i);
  return v;
}

TEST_F(Files, AtomicWriteCompletesAndLeavesNoPart) {
  const fs::path file = dir_ / "sub" / "a.h5";
  write_atomically(file, [](File& f) {
    Group g = f.create_group("g");
    Appender<double> a(g, "x", 16);
    for (double x : ramp(100)) a.push(x);
    a.flush();
  });
  EXPECT_EQ(names(), (std::vector<std::string>{"sub", "sub/a.h5"}));
  File f(file, File::Mode::read);
  EXPECT_EQ(f.read_reals("g/x"), ramp(100));
}

TEST_F(Files, AnExceptionInTheBodyLeavesNothing) {
  const fs::path file = dir_ / "a.h5";
  EXPECT_THROW(write_atomically(file,
                                [](File& f) {
                                  f.write("x", ramp(1000));
                                  throw std::logic_error("injected");
                                }),
               std::logic_error);  // not turned into a WriteError
  EXPECT_TRUE(names().empty());
}

TEST_F(Files, AFailedWriteInHdf5sCacheIsAWriteErrorAndLeavesNothing) {
  // Small writes stay in HDF5's caches and fail only when the datasets and the file are closed:
  // the failure that used to pass silently and leave a truncated file under its final name.
  for (rlim_t limit : {rlim_t{2000}, rlim_t{20000}, rlim_t{60000}}) {
    const fs::path file = dir_ / ("limit" + std::to_string(limit) + ".h5");
    {
      FileSizeLimit lim(limit);
      EXPECT_TRUE(names_file_and(
          [&] {
            write_atomically(file, [](File& f) {
              Group g = f.create_group("series");
              Appender<double> a(g, "x", 4096);
              for (double x : noise(20000)) a.push(x);  // 160 kB
              for (int k = 0; k < 50; ++k) f.attr(std::to_string(k), std::string(100, 'x'));
            });
          },
          file, "File too large"))
          << "limit " << limit;
    }
    EXPECT_TRUE(names().empty()) << "limit " << limit;
  }
  // HDF5 still works afterwards.
  write_atomically(dir_ / "after.h5", [](File& f) { f.write("x", ramp(10)); });
  EXPECT_EQ(File(dir_ / "after.h5", File::Mode::read).read_reals("x"), ramp(10));
}

TEST_F(Files, AFailedTextWriteIsAWriteErrorAndLeavesNothing) {
  const fs::path file = dir_ / "t" / "summary.json";
  {
    FileSizeLimit lim(1000);
    EXPECT_TRUE(names_file_and([&] { write_text_atomically(file, std::string(5000, 'x')); }, file,
                               "File too large"));
  }
  EXPECT_EQ(names(), std::vector<std::string>{"t"});
  write_text_atomically(file, "{}\n");
  std::ifstream in(file);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_EQ(text, "{}\n");
  EXPECT_EQ(names(), (std::vector<std::string>{"t", "t/summary.json"}));
}

TEST_F(Files, PartFilesAreUniqueAndNameTheirWriter) {
  const fs::path a = part_path(dir_ / "x.h5"), b = part_path(dir_ / "x.h5");
  EXPECT_NE(a, b);
  EXPECT_TRUE(is_part_file(a));
  EXPECT_EQ(part_writer(a), static_cast<long>(::getpid()));
  EXPECT_EQ(a.filename().string().rfind("x.h5.", 0), 0u) << a;
  EXPECT_EQ(part_writer(dir_ / "x.h5.part"), 0);  // an older version's name
  EXPECT_EQ(part_writer(dir_ / "x.h5"), 0);
  EXPECT_FALSE(is_part_file(dir_ / "x.h5"));
}

TEST_F(Files, RemoveStalePartsKeepsThoseOfLiveWriters) {
  // A pid that surely is dead: a child that has exited and been reaped.
  const pid_t child = fork();
  if (child == 0) _exit(0);
  ASSERT_GT(child, 0);
  waitpid(child, nullptr, 0);
  ASSERT_FALSE(process_alive(child));
  ASSERT_TRUE(process_alive(::getpid()));
  const std::string dead = std::to_string(child), live = std::to_string(::getpid());
  const std::vector<std::string> files{"a.h5." + dead + "-0.part", "a.h5.part",
                                       "b.h5." + live + "-3.part", "keep.h5",
                                       "c.csv." + dead + "-1.part"};
  for (const std::string& name : files) std::ofstream(dir_ / name) << "x";
  EXPECT_EQ(remove_stale_parts(dir_), 3u);
  EXPECT_EQ(names(), (std::vector<std::string>{"b.h5." + live + "-3.part", "keep.h5"}));
}

TEST_F(Files, ASecondFolderLockIsRefusedNamingTheFolderAndTheHolder) {
  {
    FolderLock held(dir_, false);
    try {
      FolderLock second(dir_, false);
      FAIL() << "the second lock was granted";
    } catch (const FolderBusy& e) {
      EXPECT_EQ(e.holder(), static_cast<long>(::getpid()));
      EXPECT_NE(std::string(e.what()).find(dir_.string()), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(std::to_string(::getpid())), std::string::npos);
    }
    EXPECT_EQ(lock_holder(dir_), static_cast<long>(::getpid()));
  }
  FolderLock again(dir_, false);  // released with its holder
}

TEST_F(Files, AWaitingFolderLockIsGrantedWhenTheHolderLetsGo) {
  auto held = std::make_unique<FolderLock>(dir_, false);
  std::thread release([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    held.reset();
  });
  long waited_for = -1;
  const auto start = std::chrono::steady_clock::now();
  {
    FolderLock waiter(dir_, true, [&](long pid) { waited_for = pid; });
  }
  release.join();
  EXPECT_EQ(waited_for, static_cast<long>(::getpid()));
  EXPECT_GE(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(250));
}

TEST(ContentHash, IsFnv1a64) {
  EXPECT_EQ(fnv1a64_hex(""), "cbf29ce484222325");
  EXPECT_EQ(fnv1a64_hex("a"), "af63dc4c8601ec8c");
  EXPECT_EQ(fnv1a64_hex("foobar"), "85944171f73967e8");
}

}  // namespace
}  // namespace tapdecay::io
