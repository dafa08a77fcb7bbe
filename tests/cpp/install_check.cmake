# Installs the build into WORK_DIR/prefix, configures and builds examples/cpp against it, runs it.
file(REMOVE_RECURSE ${WORK_DIR})
# Only the C++ package (component cpp): it must be complete without the Python extension.
execute_process(COMMAND ${CMAKE_CMD} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix --component cpp
  RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "cmake --install failed (${rc})")
endif()
execute_process(COMMAND ${CMAKE_CMD} -S ${SOURCE_DIR}/examples/cpp -B ${WORK_DIR}/build
  -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix -DCMAKE_BUILD_TYPE=Release RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "configuring examples/cpp against the installed package failed (${rc})")
endif()
execute_process(COMMAND ${CMAKE_CMD} --build ${WORK_DIR}/build RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "building examples/cpp failed (${rc})")
endif()
# The installed robots (share/curvetrack/robots) are found through the search path.
set(ENV{CURVETRACK_ROBOT_PATH} ${WORK_DIR}/prefix/share/curvetrack/robots)
execute_process(COMMAND ${WORK_DIR}/build/01_forward_kinematics RESULT_VARIABLE rc OUTPUT_VARIABLE out)
message(STATUS "${out}")
if(rc)
  message(FATAL_ERROR "example 01_forward_kinematics failed (${rc})")
endif()
if(NOT out MATCHES "abb_irb6640_180_255")
  message(FATAL_ERROR "example output lacks the robot name")
endif()
# Example 02: the chain curve -> placement -> program -> emulator -> adjustment; it fails unless the
# adjustment lowered the error.
execute_process(COMMAND ${WORK_DIR}/build/02_program_and_adjust WORKING_DIRECTORY ${WORK_DIR}
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "${out}${err}")
if(rc)
  message(FATAL_ERROR "example 02_program_and_adjust failed (${rc})")
endif()
if(NOT EXISTS ${WORK_DIR}/02_adjusted_program.json)
  message(FATAL_ERROR "example 02 wrote no program")
endif()
