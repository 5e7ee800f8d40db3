# Independent reference solutions by Ipopt: the NMPC's NLP solved by Newton
# steps on its exact Hessian, and the long-horizon push-recovery problem.
# For the tests and the studies in tools/ only: never linked into the
# controller or the programs of the loop.
add_library(ipopt_reference
  dense_sensitivities.cpp
  ipopt_reference.cpp
  push_recovery.cpp)
target_include_directories(ipopt_reference PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ipopt_reference
  PUBLIC controller
  PRIVATE PkgConfig::IPOPT nmpc_warnings)
