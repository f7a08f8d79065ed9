# Tests are organised by module. Labels: "unit" (fast, default), "physics" (slower reference checks,
# still in the default run), "stress" (stability suite; run with `ctest -L stress`), "long" (excluded
# from the default run).
#   tapdecay_test(NAME SOURCES ... LIBS ... [LABEL l] [TIMEOUT s] [CLI])
# CLI: the test runs the `tapdecay` binary (tests/support/cli.hpp); TAPDECAY_CLI is its path.
function(tapdecay_test name)
  cmake_parse_arguments(T "CLI" "LABEL;TIMEOUT" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} tapdecay_warnings GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  if(T_CLI)
    target_compile_definitions(${name} PRIVATE TAPDECAY_CLI="$<TARGET_FILE:tapdecay>")
    add_dependencies(${name} tapdecay)
  endif()
  # A test that can load a case gets every module's case keys registered (tests/case_keys.cpp).
  if(T_LIBS MATCHES "tapdecay_(core|dem|bsr|bridge|app)")
    target_link_libraries(${name} PRIVATE tapdecay_test_case_keys)
  endif()
  if(NOT T_LABEL)
    set(T_LABEL unit)
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} TIMEOUT ${T_TIMEOUT}
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60)
endfunction()

add_library(tapdecay_test_case_keys OBJECT case_keys.cpp)
target_link_libraries(tapdecay_test_case_keys PUBLIC tapdecay_app PRIVATE tapdecay_warnings)

add_subdirectory(core)
add_subdirectory(theory)
add_subdirectory(dem)
add_subdirectory(bsr)
add_subdirectory(io)
add_subdirectory(bridge)
add_subdirectory(app)
add_subdirectory(postprocess)
add_subdirectory(fuzz)
add_subdirectory(hostile)
