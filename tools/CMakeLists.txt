# Study programs: they answer questions about the controller (docs/), by
# Ipopt references and closed-loop runs. Built, not run, by the test build.
add_executable(tip_push_bound tip_push_bound.cpp)
target_link_libraries(tip_push_bound PRIVATE ipopt_reference plant_model CLI11::CLI11 fmt::fmt nmpc_warnings)

add_executable(iterations_study iterations_study.cpp)
target_link_libraries(iterations_study PRIVATE ipopt_reference testbench_core CLI11::CLI11 fmt::fmt nmpc_warnings)
