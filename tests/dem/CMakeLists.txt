tapdecay_test(dem_contact_test SOURCES test_contact.cpp LIBS tapdecay_dem LABEL unit)
tapdecay_test(dem_column_test SOURCES test_column.cpp LIBS tapdecay_dem LABEL physics)
tapdecay_test(dem_stress_test SOURCES test_stress.cpp LIBS tapdecay_dem LABEL stress TIMEOUT 1200)
tapdecay_test(dem_event_driven_test SOURCES test_event_driven.cpp LIBS tapdecay_dem LABEL physics TIMEOUT 600)
