# The Python post-processing scripts (postprocess/), tested on synthetic HDF5 files with Debian's
# interpreter (numpy, h5py, matplotlib, scipy). See postprocess/README.md.
function(postprocess_test name module)
  add_test(NAME postprocess.${name}
    COMMAND /usr/bin/python3 -m unittest -v ${module}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  # The scripts get their theory and fits from this build's binary (postprocess/tdtheory.py).
  set_tests_properties(postprocess.${name} PROPERTIES LABELS unit
    ENVIRONMENT "MPLBACKEND=Agg;TAPDECAY=${PROJECT_BINARY_DIR}/src/cli/tapdecay")
endfunction()

postprocess_test(unittest test_postprocess)
# The bridge's space-time plot (docs/bridge.md).
postprocess_test(plot_cg test_plot_cg)
# The engines' comparison metrics and the kernel calibration (docs/bridge.md, "Comparing the engines", "Kernel calibration").
postprocess_test(compare test_compare)
# The verdict report (docs/bridge.md, "The verdict report").
postprocess_test(report test_report)
# Fig. 6: the collapse-quality metric and the per-L Eq. 5 fits.
postprocess_test(fig6 test_fig6)
# Figs. 7-8: f(mu), the fit of k1 and k2 recovered from synthetic data, the collapse metrics, and
# the script on a synthetic friction sweep.
postprocess_test(fig7 test_fig7)
# The bridge to the C++ theory and fit (postprocess/tdtheory.py).
postprocess_test(tdtheory test_tdtheory)
