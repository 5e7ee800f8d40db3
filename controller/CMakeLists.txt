# The NMPC: discretisation, sensitivities, QP, SQP, estimator, control step.
# It depends on the model only (plant_model), never on a simulator.
add_library(controller
  nmpc_config.cpp
  euler_model.cpp
  shooting.cpp
  terminal_cost.cpp
  lq_step.cpp
  goldfarb_idnani.cpp
  goldfarb_idnani_factors.cpp
  paired_rows.cpp
  nmpc_qp.cpp
  sqp.cpp
  state_estimator.cpp
  ekf_estimator.cpp
  step_clock.cpp
  nmpc_controller.cpp)
target_include_directories(controller PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(controller
  PUBLIC plant_model
  PRIVATE nmpc_warnings)
