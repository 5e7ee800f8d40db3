# contract: NMPC_DEMAND, the checks at every library's entry points.
add_library(contract contract.cpp)
target_include_directories(contract PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(contract PUBLIC fmt::fmt PRIVATE nmpc_warnings)

# plant_model: what the controller needs of the physics (parameters, the
# lumped-constant derivation, eq. (17)); nothing heavier, so that the
# controller links no simulator.
add_library(plant_model
  input_error.cpp
  yaml_reader.cpp
  parameter_keys.cpp
  physical_parameters.cpp
  lumped_constants.cpp
  cartpole_ode.cpp)
target_include_directories(plant_model PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(plant_model
  PUBLIC contract Eigen3::Eigen yaml-cpp fmt::fmt
  PRIVATE nmpc_warnings)

# plant: the simulated rigs and their sensors.
add_library(plant
  encoder.cpp
  reference_plant.cpp
  bullet_plant.cpp)
target_link_libraries(plant
  PUBLIC plant_model
  PRIVATE sundials_cvode_deps PkgConfig::BULLET nmpc_warnings)
