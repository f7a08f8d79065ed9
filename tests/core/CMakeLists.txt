tapdecay_test(core_case_test SOURCES test_case.cpp LIBS tapdecay_core LABEL unit TIMEOUT 60)
# Tests of documented behaviour that src/ does not deliver yet (see the comments in the file); add
# test_case_known_bugs.cpp to the SOURCES above once fixed.
