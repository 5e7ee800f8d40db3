find_package(benchmark REQUIRED)
add_executable(nmpc_bench nmpc_bench.cpp)
target_link_libraries(nmpc_bench PRIVATE controller plant benchmark::benchmark nmpc_warnings)

add_executable(plant_bench plant_bench.cpp)
target_link_libraries(plant_bench PRIVATE plant benchmark::benchmark nmpc_warnings)

add_executable(render_bench render_bench.cpp)
target_link_libraries(render_bench PRIVATE render testbench_core benchmark::benchmark nmpc_warnings)
target_compile_definitions(render_bench PRIVATE NMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

# The rig path: loopback round trip, and a real-time run of the two programs.
add_executable(rig_bench rig_bench.cpp)
target_link_libraries(rig_bench PRIVATE testbench_core realtime nmpc_warnings)
target_compile_definitions(rig_bench PRIVATE NMPC_PROGRAM_DIR="$<TARGET_FILE_DIR:nmpc-controller>"
                           NMPC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(rig_bench nmpc-controller rig-emulator)
