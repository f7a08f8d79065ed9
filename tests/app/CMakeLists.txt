tapdecay_test(app_sweep_test SOURCES test_run_sweep.cpp test_app_regressions.cpp LIBS tapdecay_app LABEL unit TIMEOUT 120)

tapdecay_test(cli_test SOURCES test_cli.cpp LIBS tapdecay_app LABEL unit TIMEOUT 120)
target_compile_definitions(cli_test PRIVATE TAPDECAY_CLI="$<TARGET_FILE:tapdecay>")
add_dependencies(cli_test tapdecay)

# Hostile input: limits, --set, ranges, run names, cg input (src/app/limits.cpp, src/core/case.cpp).
tapdecay_test(cli_input_test SOURCES test_input_limits.cpp LIBS tapdecay_app LABEL unit TIMEOUT 300)
target_compile_definitions(cli_input_test PRIVATE TAPDECAY_CLI="$<TARGET_FILE:tapdecay>")
add_dependencies(cli_input_test tapdecay)

tapdecay_test(app_bsr_engine_test SOURCES test_bsr_engine.cpp LIBS tapdecay_app LABEL physics)
tapdecay_test(app_box3d_output_test SOURCES test_box3d_output.cpp LIBS tapdecay_app LABEL unit TIMEOUT 120)
tapdecay_test(app_recipes_test SOURCES test_recipes.cpp LIBS tapdecay_app LABEL unit TIMEOUT 300)

# docs/cases.md, docs/output.md and postprocess/tdschema.py are generated from the code's tables.
add_test(NAME docs.generated COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/regen-docs.sh --check)
set_tests_properties(docs.generated PROPERTIES LABELS unit
  ENVIRONMENT "TAPDECAY=$<TARGET_FILE:tapdecay>")

# The CLI's files on a full disk, with two processes at once, in a locked or moved sweep folder.
tapdecay_test(cli_files_test SOURCES test_cli_files.cpp LIBS tapdecay_app LABEL unit TIMEOUT 120)
target_compile_definitions(cli_files_test PRIVATE TAPDECAY_CLI="$<TARGET_FILE:tapdecay>")
add_dependencies(cli_files_test tapdecay)
tapdecay_test(app_checkpoint_test SOURCES test_checkpoint.cpp LIBS tapdecay_app LABEL unit TIMEOUT 120)
target_compile_definitions(app_checkpoint_test PRIVATE TAPDECAY_CLI="$<TARGET_FILE:tapdecay>")
add_dependencies(app_checkpoint_test tapdecay)

# `tapdecay import mercury` on MercuryDPM-format files written by the test (src/app/import*.cpp).
tapdecay_test(app_import_test SOURCES test_import.cpp LIBS tapdecay_app LABEL unit TIMEOUT 300)
target_compile_definitions(app_import_test PRIVATE TAPDECAY_CLI="$<TARGET_FILE:tapdecay>"
  TAPDECAY_POSTPROCESS="${PROJECT_SOURCE_DIR}/postprocess")
add_dependencies(app_import_test tapdecay)
# `tapdecay export lammps` without LAMMPS (docs/lammps.md).
tapdecay_test(app_export_lammps_test SOURCES test_export_lammps.cpp LIBS tapdecay_app LABEL unit TIMEOUT 120)
target_compile_definitions(app_export_lammps_test PRIVATE TAPDECAY_CLI="$<TARGET_FILE:tapdecay>")
add_dependencies(app_export_lammps_test tapdecay)

# The LAMMPS round trip of one ball (needs `lmp`; label peers, skipped without it).
add_test(NAME lammps.roundtrip_single_ball
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lammps_roundtrip.sh $<TARGET_FILE:tapdecay> lmp)
set_tests_properties(lammps.roundtrip_single_ball PROPERTIES LABELS peers SKIP_RETURN_CODE 77
  TIMEOUT 300)
# `tapdecay import lammps` on LAMMPS-format files written by the test (docs/lammps.md).
tapdecay_test(app_import_lammps_test SOURCES test_import_lammps.cpp LIBS tapdecay_app LABEL unit TIMEOUT 120)
