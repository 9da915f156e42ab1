# The exported CMake package: install probe into a scratch prefix, build a separate project
# against it with find_package(probe), and run that project and the installed tool.
# (Not under the sanitizers: the installed library would need their runtime in the consumer.)
if(NOT PROBE_SANITIZE)
  add_test(NAME package.find_package_and_link
    COMMAND ${CMAKE_COMMAND}
      -DPROBE_BUILD_DIR=${PROJECT_BINARY_DIR}
      -DCONSUMER_SOURCE=${CMAKE_CURRENT_SOURCE_DIR}/consumer
      -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/package-test
      -DSAMPLE=${PROBE_SHARED_DATA}/probes/latlong/city.exr
      -DGENERATOR=${CMAKE_GENERATOR}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/run_package_test.cmake)
  set_tests_properties(package.find_package_and_link PROPERTIES LABELS package TIMEOUT 600)
endif()
