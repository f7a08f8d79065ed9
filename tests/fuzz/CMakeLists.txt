# The case loader's mutation fuzzer (fuzz_case.cpp). The default suite runs a small count; under
# AddressSanitizer/UBSan (-DTAPDECAY_SANITIZE=ON, .ci/run) it runs more:
#   build-asan/tests/fuzz/fuzz_case --seeds cases --count 10000
add_executable(fuzz_case fuzz_case.cpp)
target_link_libraries(fuzz_case PRIVATE tapdecay_app tapdecay_warnings)
add_test(NAME fuzz.case_loader
  COMMAND fuzz_case --seeds ${PROJECT_SOURCE_DIR}/cases --count 2000 --seed 1
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
set_tests_properties(fuzz.case_loader PROPERTIES LABELS unit TIMEOUT 300)
