# Driven by ctest (see CMakeLists.txt beside this file).
file(REMOVE_RECURSE "${WORK_DIR}")
set(prefix "${WORK_DIR}/prefix")

function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  set(last_output "${out}" PARENT_SCOPE)
endfunction()

run(${CMAKE_COMMAND} --install "${PROBE_BUILD_DIR}" --prefix "${prefix}")
foreach(installed include/probe/core/image_io.h include/probe/version.h lib/libprobe.a
        lib/cmake/probe/probeConfig.cmake bin/probe lib/probe/libprobe_oiio.so)
  if(NOT EXISTS "${prefix}/${installed}")
    message(FATAL_ERROR "install() did not install ${installed}")
  endif()
endforeach()

run(${CMAKE_COMMAND} -S "${CONSUMER_SOURCE}" -B "${WORK_DIR}/build" -G "${GENERATOR}"
    -DCMAKE_BUILD_TYPE=Release "-DCMAKE_PREFIX_PATH=${prefix}")
run(${CMAKE_COMMAND} --build "${WORK_DIR}/build")
run("${WORK_DIR}/build/consumer" "${SAMPLE}" "${WORK_DIR}/copy.exr")
message(STATUS "consumer: ${last_output}")
if(NOT last_output MATCHES "512 x 256")
  message(FATAL_ERROR "consumer printed the wrong size: ${last_output}")
endif()
run("${prefix}/bin/probe" info "${WORK_DIR}/copy.exr")
if(NOT last_output MATCHES "latlong")
  message(FATAL_ERROR "installed probe info did not recognise the copy: ${last_output}")
endif()
# A format that needs the OpenImageIO module, through the installed tool and its installed module.
run("${prefix}/bin/probe" convert "${WORK_DIR}/copy.exr" -o "${WORK_DIR}/copy.png" --to latlong)
run("${prefix}/bin/probe" info "${WORK_DIR}/copy.png")
if(NOT last_output MATCHES "png")
  message(FATAL_ERROR "installed probe info did not read the PNG: ${last_output}")
endif()
