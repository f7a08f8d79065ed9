add_library(tapdecay_io STATIC hdf5.cpp files.cpp)
target_include_directories(tapdecay_io PUBLIC ${PROJECT_SOURCE_DIR}/include ${HDF5_INCLUDE_DIRS})
target_compile_definitions(tapdecay_io PUBLIC ${HDF5_DEFINITIONS})
target_link_libraries(tapdecay_io PUBLIC ${HDF5_LIBRARIES} PRIVATE tapdecay_warnings)
