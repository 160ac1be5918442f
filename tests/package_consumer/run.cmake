# Installs the tandem build into a scratch prefix, then configures and builds a consumer project with
# find_package(tandem) against it and runs it.
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${TANDEM_BINARY_DIR} --prefix ${WORK_DIR}/prefix
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(rc)
  message(FATAL_ERROR "install failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${CONSUMER_SOURCE_DIR} -B ${WORK_DIR}/build
                        -DCMAKE_PREFIX_PATH=${WORK_DIR}/prefix RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "consumer configure failed: ${rc}")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "consumer build failed: ${rc}")
endif()
execute_process(COMMAND ${WORK_DIR}/build/consumer RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "consumer run failed: ${rc}")
endif()
# The installed program finds its bundled presets and data in the install's share/tandem (relative to
# the program, so in this scratch prefix too), never in the build's source tree.
if(EXISTS ${WORK_DIR}/prefix/bin/tandem)
  execute_process(COMMAND ${WORK_DIR}/prefix/bin/tandem replay --params preset:fsm/default_knee
                          --trial data:btk_plugingait/PiG_Motion3_FF_angles.csv --out ${WORK_DIR}/run
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_VARIABLE err)
  if(rc)
    message(FATAL_ERROR "installed tandem replay with bundled names failed: ${rc} ${err}")
  endif()
  file(READ ${WORK_DIR}/run/run.json run_json)
  string(FIND "${run_json}" "${WORK_DIR}/prefix/share/tandem/params/fsm/default_knee.json" at)
  if(at EQUAL -1)
    message(FATAL_ERROR "the installed program did not read its own share/tandem: ${run_json}")
  endif()
endif()
