add_library(tapdecay_dem STATIC column1d.cpp run.cpp)
target_link_libraries(tapdecay_dem PUBLIC tapdecay_core PRIVATE tapdecay_warnings)
