tapdecay_test(theory_test SOURCES test_theory.cpp LIBS tapdecay_theory LABEL unit)
tapdecay_test(fit_test SOURCES test_fit.cpp LIBS tapdecay_theory LABEL unit)
