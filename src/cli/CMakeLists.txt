add_executable(tapdecay main.cpp)
target_link_libraries(tapdecay PRIVATE tapdecay_app CLI11::CLI11 tapdecay_warnings)
