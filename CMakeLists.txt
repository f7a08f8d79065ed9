cmake_minimum_required(VERSION 3.25)
project(tapdecay VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TAPDECAY_WERROR "Treat compiler warnings as errors" ON)
option(TAPDECAY_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(TAPDECAY_TESTS "Build the tests" ON)
option(TAPDECAY_BENCH "Build the benchmarks in bench/" ON)

# Dependencies: all Debian 12 packages (scripts/install-deps.sh). Found even where not used yet, so
# that a missing one fails at configure time, not in a later module.
find_package(Threads REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS REQUIRED COMPONENTS cvode nvecserial sunmatrixband sunlinsolband sunlinsolspgmr)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(toml11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)

# Version string stored in every output file.
execute_process(COMMAND git describe --always --dirty --tags
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} OUTPUT_VARIABLE TAPDECAY_GIT
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT TAPDECAY_GIT)
  set(TAPDECAY_GIT "unknown")
endif()

add_library(tapdecay_warnings INTERFACE)
target_compile_options(tapdecay_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
  -Wno-sign-conversion)
if(TAPDECAY_WERROR)
  target_compile_options(tapdecay_warnings INTERFACE -Werror)
endif()
if(TAPDECAY_SANITIZE)
  # GCC 12 with ASan warns falsely (maybe-uninitialized) inside libstdc++'s <regex>.
  target_compile_options(tapdecay_warnings INTERFACE -Wno-error=maybe-uninitialized)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# Modules: core <- theory <- dem <- app (run, sweep, fit) <- cli; io is used by app.
add_subdirectory(src)

if(TAPDECAY_BENCH AND EXISTS ${PROJECT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()

if(TAPDECAY_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
