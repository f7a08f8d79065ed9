tapdecay_test(app_sweep_test SOURCES test_run_sweep.cpp test_app_regressions.cpp LIBS tapdecay_app LABEL unit TIMEOUT 120)

tapdecay_test(cli_test SOURCES test_cli.cpp LIBS tapdecay_app LABEL unit TIMEOUT 120 CLI)

# Hostile input: limits, --set, ranges, run names, cg input (src/app/limits.cpp, src/core/case.cpp).
tapdecay_test(cli_input_test SOURCES test_input_limits.cpp LIBS tapdecay_app LABEL unit TIMEOUT 300 CLI)

tapdecay_test(app_bsr_engine_test SOURCES test_bsr_engine.cpp LIBS tapdecay_app LABEL physics)
tapdecay_test(app_box3d_output_test SOURCES test_box3d_output.cpp LIBS tapdecay_app LABEL unit TIMEOUT 120)
tapdecay_test(app_recipes_test SOURCES test_recipes.cpp LIBS tapdecay_app LABEL unit TIMEOUT 300)

# docs/cases.md, docs/output.md and postprocess/tdschema.py are generated from the code's tables.
add_test(NAME docs.generated COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/regen-docs.sh --check)
set_tests_properties(docs.generated PROPERTIES LABELS unit
  ENVIRONMENT "TAPDECAY=$<TARGET_FILE:tapdecay>")

# The CLI's files on a full disk, with two processes at once, in a locked or moved sweep folder.
tapdecay_test(cli_files_test SOURCES test_cli_files.cpp LIBS tapdecay_app LABEL unit TIMEOUT 120 CLI)
tapdecay_test(app_checkpoint_test SOURCES test_checkpoint.cpp LIBS tapdecay_app LABEL unit TIMEOUT 120 CLI)
# Sweeps in shards and their merge, through the CLI (src/app/shard.cpp, merge.cpp).
tapdecay_test(app_shard_test SOURCES test_shard.cpp LIBS tapdecay_app LABEL unit TIMEOUT 300 CLI)
# scripts/hosts-sweep.sh (3 local shards, xargs) and scripts/slurm-sweep.sh (fake SLURM_* and sbatch)
# against the one-machine sweep (~5 s).
add_test(NAME app.sweep_scripts COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/sweep_scripts_test.sh
  $<TARGET_FILE:tapdecay>)
set_tests_properties(app.sweep_scripts PROPERTIES LABELS unit TIMEOUT 120)

# `tapdecay import mercury` on MercuryDPM-format files written by the test (src/app/import*.cpp).
tapdecay_test(app_import_test SOURCES test_import.cpp LIBS tapdecay_app LABEL unit TIMEOUT 300 CLI)
target_compile_definitions(app_import_test PRIVATE TAPDECAY_POSTPROCESS="${PROJECT_SOURCE_DIR}/postprocess")
# `tapdecay export lammps` without LAMMPS (docs/lammps.md).
tapdecay_test(app_export_lammps_test SOURCES test_export_lammps.cpp LIBS tapdecay_app LABEL unit TIMEOUT 120 CLI)

# The LAMMPS round trip of one ball (needs `lmp`; label peers, skipped without it).
add_test(NAME lammps.roundtrip_single_ball
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/lammps_roundtrip.sh $<TARGET_FILE:tapdecay> lmp)
set_tests_properties(lammps.roundtrip_single_ball PROPERTIES LABELS peers SKIP_RETURN_CODE 77
  TIMEOUT 300)
# The frictional box3d bench beside LAMMPS at a tiny size: the bed's mean state agrees within
# chaos (bench/box3d_vs_lammps.py --check; needs `lmp`, skipped without it).
if(TARGET tapdecay_box3d_throughput)
  add_test(NAME lammps.box3d_bench_friction
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/bench/box3d_vs_lammps.py --check --n 200 --width 5
      --settle-steps 100000 --settled-steps 500 --tapped-steps 16668 --threads 1 --friction 0,0.5
      --bench $<TARGET_FILE:tapdecay_box3d_throughput> --results ${CMAKE_CURRENT_BINARY_DIR}/box3d_bench_friction)
  set_tests_properties(lammps.box3d_bench_friction PROPERTIES LABELS peers SKIP_RETURN_CODE 77
    TIMEOUT 300)
endif()
# `tapdecay import lammps` on LAMMPS-format files written by the test (docs/lammps.md).
tapdecay_test(app_import_lammps_test SOURCES test_import_lammps.cpp LIBS tapdecay_app LABEL unit TIMEOUT 120)
