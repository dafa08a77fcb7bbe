file(GLOB CURVETRACK_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${CURVETRACK_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE curvetrack::curvetrack)
  target_compile_definitions(${name} PRIVATE CURVETRACK_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # Shared curve placements of the tests (tests/cpp/test_paths.hpp).
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/cpp)
endforeach()
