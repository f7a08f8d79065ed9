# Bridge tests: coarse-graining against independent references.
tapdecay_test(bridge_cg_test SOURCES test_coarse_grain.cpp LIBS tapdecay_bridge LABEL unit TIMEOUT 120)

# The CG time series of a DEM run file and `tapdecay cg` (run as a subprocess).
tapdecay_test(bridge_run_test SOURCES test_cg_run.cpp LIBS tapdecay_app LABEL unit TIMEOUT 120 CLI)

# A continuum run started from a coarse-grained state.
tapdecay_test(bridge_continuum_test SOURCES test_continuum.cpp LIBS tapdecay_bridge LABEL unit TIMEOUT 120)

# Coarse-graining of slot2d and box3d runs: profiles, full grids, FFT, lateral images, bad keys.
tapdecay_test(bridge_multi_test SOURCES test_cg_multi.cpp LIBS tapdecay_app LABEL unit TIMEOUT 300 CLI)
