add_library(tapdecay_dem STATIC column1d.cpp box3d.cpp run.cpp keys.cpp)
target_link_libraries(tapdecay_dem PUBLIC tapdecay_core PRIVATE tapdecay_warnings)
# The multi-column scenes' force loop is parallel (deterministic for any thread count).
target_link_libraries(tapdecay_dem PUBLIC OpenMP::OpenMP_CXX)
