# cmake -DBUILD_DIR=... -DSOURCE_DIR=examples/cpp -DWORK_DIR=... -DGENERATOR=... -DCXX=... [-DLAUNCHER=ccache]
#       [-DFLAGS=...] -P consumer_test.cmake
# Installs BUILD_DIR into WORK_DIR/prefix, builds SOURCE_DIR against it in WORK_DIR/build, runs it.
file(REMOVE_RECURSE ${WORK_DIR})

function(step)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "'${ARGN}' failed (${rc}):\n${out}\n${err}")
  endif()
  set(step_output "${out}" PARENT_SCOPE)
endfunction()

step(${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/prefix)
foreach(f lib/cmake/ActiveAero/ActiveAeroConfig.cmake lib/cmake/ActiveAero/ActiveAeroConfigVersion.cmake
          include/aero/core/trim.hpp include/aero/models/vehicle_plant.hpp include/aero/solvers/registry.hpp
          bin/activeaero)
  if(NOT EXISTS ${WORK_DIR}/prefix/${f})
    message(FATAL_ERROR "the install has no ${f}")
  endif()
endforeach()

set(configure ${CMAKE_COMMAND} -S ${SOURCE_DIR} -B ${WORK_DIR}/build -G ${GENERATOR} -DCMAKE_BUILD_TYPE=Release
    -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix)
if(LAUNCHER)
  list(APPEND configure -DCMAKE_CXX_COMPILER_LAUNCHER=${LAUNCHER})
endif()
if(FLAGS)
  list(APPEND configure "-DCMAKE_CXX_FLAGS=${FLAGS}")
endif()
step(${configure})
step(${CMAKE_COMMAND} --build ${WORK_DIR}/build)
step(${WORK_DIR}/build/duffing_servo)
message("${step_output}")
