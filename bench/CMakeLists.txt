# Benchmarks (bench/README.md). Not tests: nothing here is registered with ctest. One small program,
# so the default build stays fast; configure with -DTAPDECAY_BENCH=OFF to skip it altogether.
add_executable(tapdecay_dt_study dt_study.cpp)
target_link_libraries(tapdecay_dt_study PRIVATE tapdecay_app tapdecay_warnings)
add_executable(tapdecay_bsr_work_precision bsr_work_precision.cpp)
target_link_libraries(tapdecay_bsr_work_precision PRIVATE tapdecay_app tapdecay_warnings)
# The bridge (docs/bridge.md): coarse-graining, direct sum against the FFT path.
add_executable(tapdecay_cg_fft cg_fft.cpp)
target_link_libraries(tapdecay_cg_fft PRIVATE tapdecay_bridge tapdecay_warnings)
add_executable(tapdecay_box3d_throughput box3d_throughput.cpp)
target_link_libraries(tapdecay_box3d_throughput PRIVATE tapdecay_app tapdecay_warnings)
# The collisional BSR kernel's restitution against eps at 1..8 nodes per particle (docs/bsr.md).
add_executable(tapdecay_bsr_restitution bsr_restitution.cpp)
target_link_libraries(tapdecay_bsr_restitution PRIVATE tapdecay_bsr tapdecay_warnings)
# The 2D/3D continuum kernel sum: FFT against the direct sums (docs/bsr.md).
add_executable(tapdecay_bsr_kernel_sum bsr_kernel_sum.cpp)
target_link_libraries(tapdecay_bsr_kernel_sum PRIVATE tapdecay_bsr tapdecay_warnings)
# The 2D/3D Eulerian solver: cost per rhs and per simulated time, Adams against BDF + GMRES.
add_executable(tapdecay_bsr_grid_eulerian bsr_grid_eulerian.cpp)
target_link_libraries(tapdecay_bsr_grid_eulerian PRIVATE tapdecay_bsr tapdecay_warnings)

# The collisional_eulerian kernel: restitution at d/8-d/32 and the Eq. 17 budget split (docs/bsr.md).
add_executable(tapdecay_bsr_eulerian_collisional bsr_eulerian_collisional.cpp)
target_link_libraries(tapdecay_bsr_eulerian_collisional PRIVATE tapdecay_bsr tapdecay_warnings)
