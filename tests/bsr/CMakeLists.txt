tapdecay_test(bsr_cvode_test SOURCES test_cvode.cpp LIBS tapdecay_bsr LABEL unit)
