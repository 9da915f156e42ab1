add_executable(probe_cli
  main.cpp
  cmd_assemble.cpp
  cmd_convert.cpp
  cmd_info.cpp
  cmd_simulate.cpp
  cmd_render.cpp
  cmd_preview.cpp
  cmd_prefilter.cpp
  cmd_sh.cpp
  cmd_dfg.cpp
)
set_target_properties(probe_cli PROPERTIES OUTPUT_NAME probe
  RUNTIME_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/bin")
target_link_libraries(probe_cli PRIVATE probe::probe probe::preview probe::viewer CLI11::CLI11 nlohmann_json::nlohmann_json
  probe::build_flags)
