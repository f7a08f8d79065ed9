// Clocks shared by the C++ benches. On the shared sandbox the wall time also counts the time other
// processes held the cores, so each bench quotes CPU seconds as well, and the machine's busy time
// tells how loaded it was while a bench ran.
#pragma once

#include <sys/resource.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <string>

namespace bench_clock {

using clock_type = std::chrono::steady_clock;

inline double seconds_since(clock_type::time_point t0) {
  return std::chrono::duration<double>(clock_type::now() - t0).count();
}

inline double timespec_seconds(clockid_t id) {
  timespec ts{};
  clock_gettime(id, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// CPU seconds of the calling thread.
inline double thread_cpu_seconds() {
  return timespec_seconds(CLOCK_THREAD_CPUTIME_ID);
}

// CPU seconds of this process, all its threads.
inline double process_cpu_seconds() {
  return timespec_seconds(CLOCK_PROCESS_CPUTIME_ID);
}

// CPU seconds of this process and of its waited-for children (benches that fork their runs).
inline double own_cpu_seconds() {
  rusage a{}, b{};
  getrusage(RUSAGE_SELF, &a);
  getrusage(RUSAGE_CHILDREN, &b);
  auto sec = [](const timeval& t) {
    return static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_usec);
  };
  return sec(a.ru_utime) + sec(a.ru_stime) + sec(b.ru_utime) + sec(b.ru_stime);
}

// Busy CPU seconds of the whole machine (all processes, all cores) from /proc/stat: its difference
// from this process's CPU seconds over a phase tells how many cores other processes kept busy.
// NAN where /proc is absent.
inline double machine_busy_seconds() {
  std::ifstream f("/proc/stat");
  std::string cpu;
  double v[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  if (!(f >> cpu) || cpu != "cpu") return NAN;
  for (double& x : v)
    if (!(f >> x)) return NAN;
  const double busy = v[0] + v[1] + v[2] + v[5] + v[6] + v[7];  // all but idle and iowait
  return busy / static_cast<double>(sysconf(_SC_CLK_TCK));
}

}  // namespace bench_clock
