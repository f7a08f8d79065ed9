# More than 500 hostile command lines against the CLI (hostile.py): every refusal exits 2 with a
# message naming the key, writes nothing; nothing dies of a signal or runs past 10 s.
add_test(NAME hostile.inputs
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/hostile.py --tapdecay $<TARGET_FILE:tapdecay>)
set_tests_properties(hostile.inputs PROPERTIES LABELS unit TIMEOUT 900)
