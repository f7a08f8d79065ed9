tapdecay_test(io_hdf5_test SOURCES test_hdf5.cpp LIBS tapdecay_io LABEL unit TIMEOUT 60)
tapdecay_test(io_files_test SOURCES test_files.cpp LIBS tapdecay_io LABEL unit TIMEOUT 60)
