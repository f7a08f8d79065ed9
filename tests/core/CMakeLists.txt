tapdecay_test(core_case_test SOURCES test_case.cpp test_case_regressions.cpp LIBS tapdecay_core LABEL unit TIMEOUT 60)
tapdecay_test(core_waveform_test SOURCES test_waveform.cpp LIBS tapdecay_core LABEL unit)
