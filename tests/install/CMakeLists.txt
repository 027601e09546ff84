# The installed package as a user meets it: install this build into a fresh prefix, configure and
# build examples/cpp (its own plant; find_package(ActiveAero REQUIRED), public headers only)
# against it, run it; it checks trim, linearisation, stepinfo and two cvode-bdf runs against their
# closed forms and exits 1 if one is off.
set(consumer_flags "")
if(AERO_SANITIZE)
  # The installed libraries carry the instrumentation; the consumer links the runtime for them.
  set(consumer_flags "-fsanitize=address,undefined")
endif()
add_test(NAME install:consumer_example
  COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}/examples/cpp
          -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer -DGENERATOR=${CMAKE_GENERATOR}
          -DCXX=${CMAKE_CXX_COMPILER} "-DLAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}" "-DFLAGS=${consumer_flags}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer_test.cmake)
set_tests_properties(install:consumer_example PROPERTIES TIMEOUT 300 PASS_REGULAR_EXPRESSION "all checks passed")
