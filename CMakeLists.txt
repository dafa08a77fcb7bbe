cmake_minimum_required(VERSION 3.16)
project(curvetrack VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(BUILD_SHARED_LIBS "Build the core as a shared library" ON)
option(CURVETRACK_BUILD_TESTS "Build the C++ tests" OFF)
option(CURVETRACK_BUILD_BENCH "Build the C++ benchmarks" OFF)
option(CURVETRACK_BUILD_PYTHON "Build the Python extension (set by scikit-build-core)" OFF)
if(SKBUILD)
  set(CURVETRACK_BUILD_PYTHON ON)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(orocos_kdl REQUIRED)
find_package(urdfdom REQUIRED)
find_package(NLopt REQUIRED)
find_package(yaml-cpp REQUIRED)
# Debian's libnlopt-cxx-dev config names its target NLopt::nlopt_cxx; the C build names NLopt::nlopt.
if(TARGET NLopt::nlopt_cxx)
  set(CURVETRACK_NLOPT NLopt::nlopt_cxx)
else()
  set(CURVETRACK_NLOPT NLopt::nlopt)
endif()
find_package(Threads REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(nanoflann REQUIRED)

file(GLOB_RECURSE CURVETRACK_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/cpp/src/*.cpp)
file(GLOB_RECURSE CURVETRACK_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/cpp/include/curvetrack/*.hpp)

# The core is compiled once, as position-independent objects: they make the C++ library (shared or
# static, installed as a CMake package) and are embedded in the Python extension, so one build tree
# serves ctest, the benchmarks and the wheel.
add_library(curvetrack_objects OBJECT ${CURVETRACK_SOURCES})
set_target_properties(curvetrack_objects PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_library(curvetrack $<TARGET_OBJECTS:curvetrack_objects>)
add_library(curvetrack::curvetrack ALIAS curvetrack)

# Usage requirements shared by the objects (to compile them) and by the library (for its users).
function(curvetrack_core_usage target)
  target_include_directories(${target}
    PUBLIC
      $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/cpp/include>
      $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  # KDL headers are part of the public API (KDL::Chain); Debian's KDL config defines no target.
  target_include_directories(${target} SYSTEM PUBLIC ${orocos_kdl_INCLUDE_DIRS})
  target_link_libraries(${target}
    PUBLIC Eigen3::Eigen ${orocos_kdl_LIBRARIES} Threads::Threads
    PRIVATE urdfdom::urdfdom_model ${CURVETRACK_NLOPT} yaml-cpp nlohmann_json::nlohmann_json nanoflann::nanoflann)
endfunction()
curvetrack_core_usage(curvetrack_objects)
curvetrack_core_usage(curvetrack)
target_compile_options(curvetrack_objects PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wno-unused-parameter>)
# Where robot models are looked up by name when no search path is given.
target_compile_definitions(curvetrack_objects PRIVATE
  CURVETRACK_INSTALL_ROBOTS_DIR="${CMAKE_INSTALL_FULL_DATADIR}/curvetrack/robots"
  CURVETRACK_SOURCE_ROBOTS_DIR="${PROJECT_SOURCE_DIR}/robots")
set_target_properties(curvetrack PROPERTIES VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR})

# The C++ package (component cpp): library, headers, robots, CMake config.
install(TARGETS curvetrack EXPORT curvetrackTargets COMPONENT cpp
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY cpp/include/curvetrack DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT cpp)
install(DIRECTORY robots/ DESTINATION ${CMAKE_INSTALL_DATADIR}/curvetrack/robots COMPONENT cpp)
install(EXPORT curvetrackTargets NAMESPACE curvetrack::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/curvetrack COMPONENT cpp)
configure_package_config_file(cmake/curvetrackConfig.cmake.in
  ${PROJECT_BINARY_DIR}/curvetrackConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/curvetrack)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/curvetrackConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/curvetrackConfig.cmake ${PROJECT_BINARY_DIR}/curvetrackConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/curvetrack COMPONENT cpp)

# The Python extension (component python, the only one the wheel installs) embeds the core's objects:
# one self-contained module per wheel.
if(CURVETRACK_BUILD_PYTHON)
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG REQUIRED)
  file(GLOB CURVETRACK_BINDINGS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bindings/*.cpp)
  pybind11_add_module(_core MODULE ${CURVETRACK_BINDINGS} $<TARGET_OBJECTS:curvetrack_objects>)
  curvetrack_core_usage(_core)
  install(TARGETS _core DESTINATION curvetrack COMPONENT python)
  install(DIRECTORY robots/ DESTINATION curvetrack/robots COMPONENT python)
endif()

if(CURVETRACK_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()
if(CURVETRACK_BUILD_BENCH)
  add_subdirectory(bench/cpp)
endif()
