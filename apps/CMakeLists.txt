add_subdirectory(preview)
add_subdirectory(probe)
