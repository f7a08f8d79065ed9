tapdecay_test(theory_test SOURCES test_theory.cpp LIBS tapdecay_theory LABEL unit)
tapdecay_test(fit_test SOURCES test_fit.cpp LIBS tapdecay_theory LABEL unit)
tapdecay_test(tap_of_test SOURCES test_tap_of.cpp LIBS tapdecay_theory LABEL unit)
tapdecay_test(theory_commands_test SOURCES test_commands.cpp LIBS tapdecay_theory LABEL unit)
