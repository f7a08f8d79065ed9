# One static library per module; the CLI links them all.
add_subdirectory(core)
add_subdirectory(theory)
add_subdirectory(dem)
add_subdirectory(bsr)
add_subdirectory(io)
add_subdirectory(bridge)
add_subdirectory(app)
add_subdirectory(cli)
