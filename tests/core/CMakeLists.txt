tapdecay_test(core_case_test SOURCES test_case.cpp test_case_regressions.cpp test_key_registry.cpp test_case_limits.cpp LIBS tapdecay_core LABEL unit TIMEOUT 60)
target_compile_definitions(core_case_test PRIVATE TAPDECAY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
tapdecay_test(core_waveform_test SOURCES test_waveform.cpp LIBS tapdecay_core LABEL unit)
