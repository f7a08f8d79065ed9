# The bridge (issue #5): coarse-graining of particle states into continuum fields.
add_library(tapdecay_bridge STATIC coarse_grain.cpp)
target_link_libraries(tapdecay_bridge PUBLIC tapdecay_core PRIVATE PkgConfig::FFTW3 tapdecay_warnings)
