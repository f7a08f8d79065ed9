tapdecay_test(bsr_cvode_test SOURCES test_cvode.cpp LIBS tapdecay_bsr LABEL unit)
tapdecay_test(bsr_kernels_test SOURCES test_kernels.cpp LIBS tapdecay_bsr LABEL unit)
tapdecay_test(bsr_lagrangian_test SOURCES test_lagrangian.cpp LIBS tapdecay_bsr tapdecay_dem LABEL physics)
tapdecay_test(bsr_eulerian_test SOURCES test_eulerian.cpp LIBS tapdecay_bsr LABEL physics)
