# The bridge: coarse-graining of particle states into continuum fields, its time series
# in DEM run files and `tapdecay cg`.
add_library(tapdecay_bridge STATIC coarse_grain.cpp record.cpp continuum.cpp keys.cpp)
target_link_libraries(tapdecay_bridge PUBLIC tapdecay_dem tapdecay_bsr tapdecay_io tapdecay_core
  PRIVATE PkgConfig::FFTW3 tapdecay_warnings)
target_include_directories(tapdecay_bridge PRIVATE ${PROJECT_BINARY_DIR}/generated)
