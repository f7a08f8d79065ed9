# Continuum (BSR) model: the CVODE adaptor; kernels and discretisations join this library.
add_library(tapdecay_bsr STATIC cvode.cpp kernels.cpp lagrangian.cpp run.cpp eulerian.cpp settings.cpp keys.cpp collisional.cpp
  collisional_eulerian.cpp grid/cell_grid.cpp grid/convolution.cpp
  grid/eulerian_grid.cpp grid/column_preconditioner.cpp)
target_include_directories(tapdecay_bsr PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../../include)
# Debian's SUNDIALS 6.4 exports only the _shared/_static imported targets (no plain names).
target_link_libraries(tapdecay_bsr
  PUBLIC SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixband_shared
         SUNDIALS::sunlinsolband_shared SUNDIALS::sunlinsolspgmr_shared
  PUBLIC tapdecay_core
  PRIVATE PkgConfig::FFTW3 tapdecay_warnings)
