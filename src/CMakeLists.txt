# What ties the pieces together: scenarios, the closed loop, run folders, and
# the command-line programs.
# The version that every run folder records: the project's, and the commit,
# which is looked up at every build (the target below), not at configure time.
set(NMPC_COMMIT_SOURCE ${CMAKE_CURRENT_BINARY_DIR}/build_commit.cpp)
add_custom_target(nmpc_build_commit
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DOUTPUT=${NMPC_COMMIT_SOURCE}
          -P ${PROJECT_SOURCE_DIR}/cmake/build_commit.cmake
  BYPRODUCTS ${NMPC_COMMIT_SOURCE}
  COMMENT "Looking up the commit the run folders record"
  VERBATIM)
# The wire protocol (docs/protocol.md) and the board's state machine: the
# standard library only, for the controller program, the board emulator and
# the fuzzer alike.
add_library(wire wire_protocol.cpp)
target_include_directories(wire PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(wire PRIVATE nmpc_warnings)
add_library(board_state board_state.cpp)
target_link_libraries(board_state PUBLIC wire PRIVATE contract nmpc_warnings)

add_library(testbench_core
  scenario.cpp
  scenario_events.cpp
  excitation.cpp
  sim_link.cpp
  loop_records.cpp
  plausibility.cpp
  controller_loop.cpp
  board_model.cpp
  simulated_board.cpp
  closed_loop.cpp
  rig_records.cpp
  output_file.cpp
  udp_socket.cpp
  udp_link.cpp
  udp_run.cpp
  prediction_error.cpp
  replay.cpp
  run_report.cpp
  run_scenario.cpp
  sweep.cpp
  sweep_folder.cpp
  sweep_run.cpp
  parallel_runs.cpp
  suite.cpp
  suite_report.cpp
  ${NMPC_COMMIT_SOURCE})
add_dependencies(testbench_core nmpc_build_commit)
target_include_directories(testbench_core PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(testbench_core PRIVATE NMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           NMPC_VERSION="${PROJECT_VERSION}")
target_link_libraries(testbench_core
  PUBLIC controller plant board_state nlohmann_json::nlohmann_json
  PRIVATE nmpc_warnings)

# The program's side: exit statuses for what ends a command (core and render).
add_library(testbench_cli exit_status.cpp)
target_link_libraries(testbench_cli PUBLIC testbench_core render PRIVATE nmpc_warnings)

# Parameter identification from run folders (docs/identify.md): Ceres.
add_library(identify
  parameter_file_edit.cpp
  identification_model.cpp
  identify.cpp
  identify_report.cpp)
target_include_directories(identify PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(identify PRIVATE NMPC_VERSION="${PROJECT_VERSION}")
target_link_libraries(identify
  PUBLIC testbench_core render Ceres::ceres nlohmann_json::nlohmann_json
  PRIVATE fmt::fmt nmpc_warnings)

add_executable(testbench testbench_main.cpp sweep_main.cpp replay_main.cpp identify_main.cpp suite_main.cpp
                         progress_line.cpp)
target_link_libraries(testbench PRIVATE testbench_cli identify CLI11::CLI11 nmpc_warnings)


# The rig path's programs (docs/protocol.md): the controller over UDP and the
# board in software.
add_library(realtime realtime.cpp cpu_keep_awake.cpp)
target_include_directories(realtime PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(realtime PUBLIC fmt::fmt PRIVATE nmpc_warnings)
add_executable(nmpc-controller nmpc_controller_main.cpp)
target_link_libraries(nmpc-controller PRIVATE testbench_cli realtime CLI11::CLI11 nmpc_warnings)
add_executable(rig-emulator rig_emulator_main.cpp rig_emulator.cpp)
target_link_libraries(rig-emulator PRIVATE testbench_cli realtime CLI11::CLI11 nmpc_warnings)
add_dependencies(testbench rig-emulator nmpc-controller)
