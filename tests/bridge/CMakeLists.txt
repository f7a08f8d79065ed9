# Bridge tests: coarse-graining against independent references (issue #5).
tapdecay_test(bridge_cg_test SOURCES test_coarse_grain.cpp LIBS tapdecay_bridge LABEL unit TIMEOUT 120)
