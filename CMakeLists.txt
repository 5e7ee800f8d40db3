cmake_minimum_required(VERSION 3.25)
project(nmpc_testbench VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "NMPC testbench for a cart-pole inverted pendulum")

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(NMPC_WERROR "Treat warnings as errors" OFF)
option(NMPC_BUILD_TESTS "Build the GoogleTest suites" ON)
option(NMPC_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(NMPC_BUILD_TOOLS "Build the study programs of tools/ (Ipopt)" ON)

# Warnings are part of the build, not an afterthought: one interface target
# that every project target links.
add_library(nmpc_warnings INTERFACE)
target_compile_options(nmpc_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual
  $<$<BOOL:${NMPC_WERROR}>:-Werror>)

# A violated contract (plant/contract.hpp) aborts with its message in Debug
# builds, the sanitizer build among them, and throws in the others.
add_compile_definitions($<$<CONFIG:Debug>:NMPC_CONTRACTS_ABORT>)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(PkgConfig REQUIRED)
# Bullet in double precision: Debian's bullet-float64 build.
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(LIBAV REQUIRED IMPORTED_TARGET libavcodec libavformat libavutil libswscale)
find_package(Freetype REQUIRED)
# testbench identify's least squares and covariance (docs/identify.md).
find_package(Ceres REQUIRED)

# SUNDIALS: Debian's exported targets reference every optional component, so
# link the four libraries we use directly.
find_path(SUNDIALS_INCLUDE_DIR cvode/cvode.h REQUIRED)
foreach(lib cvode nvecserial sunmatrixdense sunlinsoldense)
  find_library(SUNDIALS_${lib}_LIBRARY NAMES sundials_${lib} REQUIRED)
  list(APPEND SUNDIALS_LIBRARIES ${SUNDIALS_${lib}_LIBRARY})
endforeach()
add_library(sundials_cvode_deps INTERFACE)
target_include_directories(sundials_cvode_deps SYSTEM INTERFACE ${SUNDIALS_INCLUDE_DIR})
target_link_libraries(sundials_cvode_deps INTERFACE ${SUNDIALS_LIBRARIES})

add_subdirectory(plant)
add_subdirectory(controller)
add_subdirectory(render)
add_subdirectory(src)
# The Ipopt references, for the tests and the studies only.
if(NMPC_BUILD_TESTS OR NMPC_BUILD_TOOLS)
  pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
  add_subdirectory(reference)
endif()
if(NMPC_BUILD_TOOLS)
  add_subdirectory(tools)
endif()

if(NMPC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(NMPC_BUILD_BENCH)
  add_subdirectory(bench)
endif()
