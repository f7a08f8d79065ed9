# The Python post-processing scripts (postprocess/), tested on synthetic HDF5 files with Debian's
# interpreter (numpy, h5py, matplotlib, scipy). See postprocess/README.md.
add_test(NAME postprocess.unittest
  COMMAND /usr/bin/python3 -m unittest -v test_postprocess
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(postprocess.unittest PROPERTIES LABELS unit ENVIRONMENT "MPLBACKEND=Agg")

# The bridge's space-time plot (issue #5).
add_test(NAME postprocess.plot_cg
  COMMAND /usr/bin/python3 -m unittest -v test_plot_cg
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(postprocess.plot_cg PROPERTIES LABELS unit ENVIRONMENT "MPLBACKEND=Agg")

# The engines' comparison metrics and the kernel calibration (issue #5 items 5, 6).
add_test(NAME postprocess.compare
  COMMAND /usr/bin/python3 -m unittest -v test_compare
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(postprocess.compare PROPERTIES LABELS unit ENVIRONMENT "MPLBACKEND=Agg")

# The verdict report (issue #5 item 7).
add_test(NAME postprocess.report
  COMMAND /usr/bin/python3 -m unittest -v test_report
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(postprocess.report PROPERTIES LABELS unit ENVIRONMENT "MPLBACKEND=Agg")

# Fig. 6: the collapse-quality metric and the per-L Eq. 5 fits (issue #4 item 6).
add_test(NAME postprocess.fig6
  COMMAND /usr/bin/python3 -m unittest -v test_fig6
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(postprocess.fig6 PROPERTIES LABELS unit ENVIRONMENT "MPLBACKEND=Agg")

# Figs. 7-8: f(mu), the fit of k1 and k2 recovered from synthetic data, the collapse metrics, and
# the script on a synthetic friction sweep (issue #4 item 6).
add_test(NAME postprocess.fig7
  COMMAND /usr/bin/python3 -m unittest -v test_fig7
  WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(postprocess.fig7 PROPERTIES LABELS unit ENVIRONMENT "MPLBACKEND=Agg")
