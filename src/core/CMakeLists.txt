add_library(tapdecay_core STATIC case.cpp schema.cpp protocol_keys.cpp tap.cpp)
target_include_directories(tapdecay_core PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(tapdecay_core PUBLIC toml11::toml11 PRIVATE tapdecay_warnings)
