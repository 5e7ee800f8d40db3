find_package(GTest REQUIRED)
include(GoogleTest)

# One test program per source under test, named after it (tests mirror sources).
function(nmpc_add_test name)
  cmake_parse_arguments(ARG "" "PREFIX" "SOURCES;LIBS;LABELS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gmock GTest::gtest GTest::gtest_main nmpc_warnings)
  gtest_discover_tests(${name}
    TEST_PREFIX "${ARG_PREFIX}"
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    PROPERTIES LABELS "${ARG_LABELS}"
    DISCOVERY_TIMEOUT 60)
  foreach(label ${ARG_LABELS})
    set_property(GLOBAL APPEND PROPERTY NMPC_TESTS_${label} ${name})
  endforeach()
endfunction()

nmpc_add_test(lumped_constants_test SOURCES plant/lumped_constants_test.cpp LIBS plant LABELS unit)
nmpc_add_test(physical_parameters_test SOURCES plant/physical_parameters_test.cpp LIBS plant LABELS unit)
nmpc_add_test(parameter_keys_test SOURCES plant/parameter_keys_test.cpp LIBS plant_model LABELS unit)
nmpc_add_test(yaml_reader_test SOURCES plant/yaml_reader_test.cpp LIBS plant_model LABELS unit)
nmpc_add_test(cartpole_ode_test SOURCES plant/cartpole_ode_test.cpp LIBS plant LABELS unit)
nmpc_add_test(reference_plant_test SOURCES plant/reference_plant_test.cpp LIBS plant LABELS unit)
nmpc_add_test(encoder_test SOURCES plant/encoder_test.cpp LIBS plant LABELS unit)
nmpc_add_test(angle_test SOURCES plant/angle_test.cpp LIBS plant_model LABELS unit)
nmpc_add_test(contract_test SOURCES plant/contract_test.cpp LIBS contract LABELS unit)
# The Bullet plant's tests carry the prefix "bullet." so that `ctest -R bullet` selects them.
nmpc_add_test(bullet_plant_test SOURCES plant/bullet_plant_test.cpp LIBS plant LABELS bullet PREFIX bullet.)
nmpc_add_test(all_finite_test SOURCES controller/all_finite_test.cpp LIBS controller LABELS unit)
nmpc_add_test(samples_elapsed_test SOURCES controller/samples_elapsed_test.cpp LIBS controller LABELS unit)
nmpc_add_test(euler_model_test SOURCES controller/euler_model_test.cpp LIBS controller LABELS unit)
nmpc_add_test(shooting_test SOURCES controller/shooting_test.cpp LIBS ipopt_reference LABELS unit)
nmpc_add_test(terminal_cost_test SOURCES controller/terminal_cost_test.cpp LIBS controller LABELS unit)
nmpc_add_test(lq_step_test SOURCES controller/lq_step_test.cpp LIBS controller LABELS unit)
nmpc_add_test(goldfarb_idnani_test SOURCES controller/goldfarb_idnani_test.cpp controller/qp_test_support.cpp
  LIBS controller LABELS unit)
nmpc_add_test(goldfarb_idnani_warm_start_test SOURCES controller/goldfarb_idnani_warm_start_test.cpp
  controller/qp_test_support.cpp controller/nmpc_qp_support.cpp LIBS controller LABELS unit)
nmpc_add_test(nmpc_qp_test SOURCES controller/nmpc_qp_test.cpp LIBS controller LABELS unit)
nmpc_add_test(paired_rows_test SOURCES controller/paired_rows_test.cpp LIBS controller LABELS unit)
nmpc_add_test(goldfarb_idnani_sequence_test SOURCES controller/goldfarb_idnani_sequence_test.cpp
  controller/qp_test_support.cpp controller/nmpc_qp_support.cpp LIBS controller LABELS unit)
nmpc_add_test(step_clock_test SOURCES controller/step_clock_test.cpp LIBS controller LABELS unit)
nmpc_add_test(sqp_test SOURCES controller/sqp_test.cpp LIBS ipopt_reference LABELS unit)
nmpc_add_test(state_estimator_test SOURCES controller/state_estimator_test.cpp LIBS controller LABELS unit)
nmpc_add_test(ekf_estimator_test SOURCES controller/ekf_estimator_test.cpp LIBS controller plant LABELS unit)
nmpc_add_test(nmpc_controller_test SOURCES controller/nmpc_controller_test.cpp src/allocation_counter.cpp
  LIBS controller LABELS unit)
nmpc_add_test(closed_loop_test SOURCES src/closed_loop_test.cpp LIBS testbench_core LABELS closed_loop)
nmpc_add_test(closed_loop_bullet_test SOURCES src/closed_loop_bullet_test.cpp LIBS testbench_core
              LABELS "closed_loop;bullet" PREFIX bullet.)
nmpc_add_test(scenario_test SOURCES src/scenario_test.cpp LIBS testbench_core LABELS unit)
nmpc_add_test(controller_loop_test SOURCES src/controller_loop_test.cpp src/allocation_counter.cpp LIBS testbench_core
              LABELS unit)
nmpc_add_test(plausibility_test SOURCES src/plausibility_test.cpp LIBS testbench_core LABELS unit)
nmpc_add_test(rig_records_test SOURCES src/rig_records_test.cpp LIBS testbench_core LABELS unit)
nmpc_add_test(sim_link_test SOURCES src/sim_link_test.cpp LIBS testbench_core LABELS unit)
nmpc_add_test(board_model_test SOURCES src/board_model_test.cpp LIBS testbench_core LABELS unit)
nmpc_add_test(output_file_test SOURCES src/output_file_test.cpp LIBS testbench_core LABELS unit)
nmpc_add_test(wire_protocol_test SOURCES src/wire_protocol_test.cpp src/allocation_counter.cpp LIBS wire LABELS unit)
nmpc_add_test(udp_socket_test SOURCES src/udp_socket_test.cpp LIBS testbench_core LABELS udp)
nmpc_add_test(udp_link_test SOURCES src/udp_link_test.cpp LIBS testbench_core LABELS udp)
nmpc_add_test(board_state_test SOURCES src/board_state_test.cpp src/allocation_counter.cpp LIBS board_state contract LABELS unit)
nmpc_add_test(protocol_doc_test SOURCES src/protocol_doc_test.cpp LIBS board_state LABELS unit)
# Writes tests/fuzz/corpus/wire_decode (the decoder fuzzer's seeds; scripts/fuzz.sh).
add_executable(write_wire_corpus fuzz/write_wire_corpus.cpp)
target_link_libraries(write_wire_corpus PRIVATE wire nmpc_warnings)
nmpc_add_test(testbench_cli_test SOURCES src/testbench_cli_test.cpp src/cli_support.cpp LIBS testbench_cli LABELS cli)
target_compile_definitions(testbench_cli_test PRIVATE TESTBENCH_BINARY="$<TARGET_FILE:testbench>"
                           NMPC_PROGRAM_DIR="$<TARGET_FILE_DIR:nmpc-controller>")
add_dependencies(testbench_cli_test testbench)
nmpc_add_test(prediction_error_test SOURCES src/prediction_error_test.cpp LIBS testbench_core LABELS unit)
nmpc_add_test(replay_test SOURCES src/replay_test.cpp LIBS testbench_core LABELS unit)
nmpc_add_test(replay_cli_test SOURCES src/replay_cli_test.cpp src/cli_support.cpp LIBS testbench_core LABELS cli)
target_compile_definitions(replay_cli_test PRIVATE TESTBENCH_BINARY="$<TARGET_FILE:testbench>")
add_dependencies(replay_cli_test testbench)
nmpc_add_test(sweep_test SOURCES src/sweep_test.cpp LIBS testbench_core LABELS unit)
nmpc_add_test(sweep_cli_test SOURCES src/sweep_cli_test.cpp src/cli_support.cpp LIBS testbench_core LABELS cli)
target_compile_definitions(sweep_cli_test PRIVATE TESTBENCH_BINARY="$<TARGET_FILE:testbench>")
add_dependencies(sweep_cli_test testbench)
nmpc_add_test(excitation_test SOURCES src/excitation_test.cpp LIBS testbench_core LABELS unit)
nmpc_add_test(parameter_file_edit_test SOURCES src/parameter_file_edit_test.cpp LIBS identify LABELS unit)
nmpc_add_test(identification_model_test SOURCES src/identification_model_test.cpp LIBS identify LABELS unit)
# Fits from excitation runs on the CVODE and Bullet plants (about 5 s).
nmpc_add_test(identify_test SOURCES src/identify_test.cpp LIBS identify LABELS identify)
nmpc_add_test(identify_cli_test SOURCES src/identify_cli_test.cpp src/cli_support.cpp LIBS plant_model nlohmann_json::nlohmann_json LABELS cli)
target_compile_definitions(identify_cli_test PRIVATE TESTBENCH_BINARY="$<TARGET_FILE:testbench>")
add_dependencies(identify_cli_test testbench)
nmpc_add_test(suite_cli_test SOURCES src/suite_cli_test.cpp src/cli_support.cpp LIBS testbench_core LABELS cli)
target_compile_definitions(suite_cli_test PRIVATE TESTBENCH_BINARY="$<TARGET_FILE:testbench>")
add_dependencies(suite_cli_test testbench)
# report.html of `testbench suite --video` in headless chromium (DevTools
# protocol): no console errors, every image and video loaded.
add_test(NAME report.browser
         COMMAND python3 ${PROJECT_SOURCE_DIR}/tests/suite/report_browser_test.py $<TARGET_FILE:testbench>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/report-browser
         WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
set_tests_properties(report.browser PROPERTIES LABELS report TIMEOUT 180)
# scripts/slurm/sweep.sbatch on a single-node Slurm the test starts (root).
add_test(NAME slurm.sweep
         COMMAND ${PROJECT_SOURCE_DIR}/tests/slurm/slurm_sweep_test.sh $<TARGET_FILE:testbench> ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm.sweep PROPERTIES LABELS slurm TIMEOUT 900 RUN_SERIAL TRUE)

nmpc_add_test(cpu_keep_awake_test SOURCES src/cpu_keep_awake_test.cpp src/allocation_counter.cpp LIBS realtime
              LABELS unit)

# The rig path's programs over loopback in real time (docs/protocol.md).
nmpc_add_test(rig_programs_test SOURCES src/rig_programs_test.cpp LIBS testbench_core LABELS hil)
target_compile_definitions(rig_programs_test PRIVATE NMPC_PROGRAM_DIR="$<TARGET_FILE_DIR:nmpc-controller>")
add_dependencies(rig_programs_test nmpc-controller rig-emulator testbench)

# Every shipped scenario is a test: its expectations decide.
file(GLOB NMPC_SCENARIOS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenarios/*.yaml)
foreach(file ${NMPC_SCENARIOS})
  get_filename_component(name ${file} NAME_WE)
  add_test(NAME scenario.${name}
           COMMAND testbench run ${file} --out ${CMAKE_BINARY_DIR}/scenario-runs/${name}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(scenario.${name} PROPERTIES LABELS scenario TIMEOUT 600 FIXTURES_SETUP virtual.${name})
endforeach()

# The fault-injection scenarios (issue 18, section 4), each judged by its
# own expectations.
file(GLOB NMPC_FAULTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenarios/faults/*.yaml)
foreach(file ${NMPC_FAULTS})
  get_filename_component(name ${file} NAME_WE)
  add_test(NAME faults.${name}
           COMMAND testbench run ${file} --out ${CMAKE_BINARY_DIR}/fault-runs/${name} --no-figures
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(faults.${name} PROPERTIES LABELS "scenario;faults" TIMEOUT 600 FIXTURES_SETUP virtual.${name})
endforeach()

# Random faults from the table at random times over many short runs, every
# sample checked against the invariants (issue 18, section 5).
nmpc_add_test(fault_property_test SOURCES src/fault_property_test.cpp LIBS testbench_core LABELS property)

# CI runs the paper's two experiments and a plausibility stop over UDP too:
# rig-emulator and nmpc-controller as two processes on loopback in real
# time, judged by the same expectations, and compared with the virtual-time
# runs. Both programs keep their cores awake: on a VM whose idle CPUs halt,
# waking one costs milliseconds (README, "Benchmarks").
foreach(scenario tip_disturbance swing_up faults/stuck_then_jump)
  get_filename_component(name ${scenario} NAME)
  add_test(NAME hil.${name}
           COMMAND testbench run ${PROJECT_SOURCE_DIR}/scenarios/${scenario}.yaml --set link.transport=udp
                   --set link.keep_cpus_awake=true --no-figures
                   --out ${CMAKE_BINARY_DIR}/hil-runs/${name}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(hil.${name} PROPERTIES LABELS hil TIMEOUT 120 FIXTURES_SETUP udp.${name} RUN_SERIAL TRUE)
endforeach()
# Its folders replay every command to the bit (docs/prediction.md): the
# joined one, its dt from controller/frames.csv, and nmpc-controller's own.
foreach(folder tip_disturbance tip_disturbance/controller)
  string(REPLACE "/" "_" name ${folder})
  add_test(NAME hil.replay_${name}
           COMMAND testbench replay ${CMAKE_BINARY_DIR}/hil-runs/${folder} --tolerance 0 --no-figures
                   --out ${CMAKE_BINARY_DIR}/hil-replays/${name}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(hil.replay_${name} PROPERTIES LABELS hil TIMEOUT 60 FIXTURES_REQUIRED udp.tip_disturbance)
endforeach()
add_executable(udp_vs_virtual_test src/udp_vs_virtual_test.cpp)
target_link_libraries(udp_vs_virtual_test PRIVATE nlohmann_json::nlohmann_json GTest::gtest GTest::gtest_main
                      nmpc_warnings)
target_compile_definitions(udp_vs_virtual_test PRIVATE NMPC_BINARY_DIR="${CMAKE_BINARY_DIR}")
add_test(NAME hil.udp_vs_virtual COMMAND udp_vs_virtual_test)
set_tests_properties(hil.udp_vs_virtual PROPERTIES LABELS hil FIXTURES_REQUIRED
                     "udp.tip_disturbance;virtual.tip_disturbance;udp.stuck_then_jump;virtual.stuck_then_jump")
# The robustness subset of scripts/swing_grid.py (both plants, the mismatch
# box's corners), each judged by its own expectations.
file(GLOB NMPC_ROBUSTNESS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scenarios/robustness/*.yaml)
foreach(file ${NMPC_ROBUSTNESS})
  get_filename_component(name ${file} NAME_WE)
  add_test(NAME robustness.${name}
           COMMAND testbench run ${file} --out ${CMAKE_BINARY_DIR}/robustness-runs/${name} --no-figures
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(robustness.${name} PROPERTIES LABELS robustness TIMEOUT 120)
endforeach()

# CI renders the paper's two experiments headlessly, at a reduced size.
foreach(name swing_up tip_disturbance)
  add_test(NAME video.${name}
           COMMAND testbench run ${PROJECT_SOURCE_DIR}/scenarios/${name}.yaml --video --width 640 --height 360
                   --out ${CMAKE_BINARY_DIR}/video-runs/${name}
           WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(video.${name} PROPERTIES LABELS video TIMEOUT 900)
endforeach()

nmpc_add_test(run_recording_test SOURCES render/run_recording_test.cpp LIBS render LABELS unit)
nmpc_add_test(render_video_test SOURCES render/render_video_test.cpp render/video_probe.cpp
              LIBS render testbench_core PkgConfig::LIBAV LABELS render)
nmpc_add_test(render_picture_test SOURCES render/render_picture_test.cpp render/ssim.cpp render/video_probe.cpp
              LIBS render PkgConfig::LIBAV PkgConfig::OSMESA fmt::fmt LABELS render)
# The picture test's reference frames from a video (not a test; how they were made is in the source).
add_executable(write_reference_frames render/write_reference_frames.cpp render/video_probe.cpp)
target_include_directories(write_reference_frames PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(write_reference_frames PRIVATE PkgConfig::LIBAV fmt::fmt nmpc_warnings)

# tests_unit, tests_closed_loop, tests_scenario, tests_property: what each
# label's tests run, and nothing else (scripts/sanitize.sh builds only these).
set_property(GLOBAL APPEND PROPERTY NMPC_TESTS_scenario testbench)
foreach(label unit closed_loop scenario property)
  get_property(targets GLOBAL PROPERTY NMPC_TESTS_${label})
  add_custom_target(tests_${label})
  add_dependencies(tests_${label} ${targets})
endforeach()
