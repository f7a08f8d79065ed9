# Theory of Windows-Yule et al. (2017): closed-form rest-time predictions and the least-squares fits.
add_library(tapdecay_theory STATIC theory.cpp fit.cpp commands.cpp)
target_include_directories(tapdecay_theory PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../../include)
target_link_libraries(tapdecay_theory PUBLIC Eigen3::Eigen tapdecay_core PRIVATE tapdecay_warnings)
target_compile_features(tapdecay_theory PUBLIC cxx_std_20)
