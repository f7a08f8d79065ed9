configure_file(${PROJECT_SOURCE_DIR}/include/tapdecay/version.hpp.in
  ${PROJECT_BINARY_DIR}/generated/tapdecay/version.hpp @ONLY)
add_library(tapdecay_app STATIC record.cpp run.cpp checkpoint.cpp sweep.cpp shard.cpp merge.cpp progress.cpp keys.cpp limits.cpp
  import.cpp import_mercury.cpp export_lammps.cpp import_lammps.cpp)
target_include_directories(tapdecay_app PUBLIC ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(tapdecay_app PUBLIC tapdecay_bridge tapdecay_dem tapdecay_bsr tapdecay_theory tapdecay_io fmt::fmt Threads::Threads
  PRIVATE tapdecay_warnings)
