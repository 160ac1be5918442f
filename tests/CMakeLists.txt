find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/<area>/*.cpp file joins one test program; typed tests run each core test in float and
# double. TANDEM_SOURCE_DIR locates vendored data; TANDEM_SHARED_DATA_DIR the optional ../shared/data.
file(GLOB_RECURSE TANDEM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER TANDEM_TEST_SOURCES EXCLUDE REGEX "/package_consumer/")
if(NOT TARGET tandem_sim_mujoco)
  list(FILTER TANDEM_TEST_SOURCES EXCLUDE REGEX "/sim_mujoco/")
endif()
add_executable(tandem_tests ${TANDEM_TEST_SOURCES})
if(TARGET tandem_sim_mujoco)
  target_link_libraries(tandem_tests PRIVATE tandem_sim_mujoco)
  target_compile_definitions(tandem_tests PRIVATE TANDEM_HAVE_MUJOCO=1)
endif()
target_link_libraries(tandem_tests PRIVATE ${TANDEM_EXPORTED_TARGETS} GTest::gtest GTest::gmock GTest::gtest_main tandem_warnings)
target_include_directories(tandem_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
get_filename_component(_shared_data "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
set(TANDEM_SHARED_DATA_DIR "${_shared_data}" CACHE PATH "the optional shared data folder of the optional tests (default ../shared/data)")
target_compile_definitions(tandem_tests PRIVATE TANDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                TANDEM_SHARED_DATA_DIR="${TANDEM_SHARED_DATA_DIR}"
                                                TANDEM_BINARY_DIR="${PROJECT_BINARY_DIR}")
if(TANDEM_SANITIZE)
  target_compile_definitions(tandem_tests PRIVATE TANDEM_TEST_SANITIZED=1)
endif()
if(TARGET tandem_cli)
  add_dependencies(tandem_tests tandem_cli)
  target_compile_definitions(tandem_tests PRIVATE TANDEM_CLI="$<TARGET_FILE:tandem_cli>")
endif()
if(TARGET tandem_capi)
  # the C ABI: its test links the shared library and runs the C example program
  target_link_libraries(tandem_tests PRIVATE tandem_capi)
  add_dependencies(tandem_tests tandem_capi_example)
  target_compile_definitions(tandem_tests PRIVATE TANDEM_CAPI_EXAMPLE="$<TARGET_FILE:tandem_capi_example>")
  # the structs' layout as the C compiler sees it, for the ctypes check of python/tests/test_capi.py
  add_executable(tandem_capi_layout runtime/capi_layout.c)
  target_include_directories(tandem_capi_layout PRIVATE ${PROJECT_SOURCE_DIR}/include)
  set_target_properties(tandem_capi_layout PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON)
endif()
gtest_discover_tests(tandem_tests WORKING_DIRECTORY ${PROJECT_BINARY_DIR} DISCOVERY_TIMEOUT 60
                     PROPERTIES TIMEOUT 600)

if(TARGET tandem_python)
  # The Python package (python/tests, pytest) with the interpreter the module was built for: one ctest
  # per test file. TANDEM_CLI / TANDEM_CAPI_LIB / TANDEM_BINARY_DIR let the tests compare with the C++
  # program, the C ABI and an install of this build.
  file(GLOB TANDEM_PYTHON_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/python/tests/test_*.py)
  # the Open Source Leg's source for the adapter tests (skipped when the folder is absent)
  get_filename_component(_osl_default "${PROJECT_SOURCE_DIR}/../shared/opensourceleg" ABSOLUTE)
  set(TANDEM_OSL_DIR "${_osl_default}" CACHE PATH "Open Source Leg source (opensourceleg) for python/tests/test_osl.py")
  set(_osl "${TANDEM_OSL_DIR}")
  foreach(t ${TANDEM_PYTHON_TESTS})
    get_filename_component(_name ${t} NAME_WE)
    add_test(NAME python.${_name}
             COMMAND ${TANDEM_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
             WORKING_DIRECTORY ${PROJECT_BINARY_DIR})
    set(_env "PYTHONPATH=${PROJECT_BINARY_DIR}/python" "TANDEM_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
             "TANDEM_BINARY_DIR=${PROJECT_BINARY_DIR}" "TANDEM_OSL_DIR=${_osl}" "PYTHONDONTWRITEBYTECODE=1")
    if(TARGET tandem_cli)
      list(APPEND _env "TANDEM_CLI=$<TARGET_FILE:tandem_cli>")
    endif()
    if(TARGET tandem_capi)
      list(APPEND _env "TANDEM_CAPI_LIB=$<TARGET_FILE:tandem_capi>" "TANDEM_CAPI_LAYOUT=$<TARGET_FILE:tandem_capi_layout>")
    endif()
    set_tests_properties(python.${_name} PROPERTIES ENVIRONMENT "${_env}" TIMEOUT 600)
  endforeach()
endif()

if(NOT TANDEM_SANITIZE)
  # find_package(tandem) from another project against an install of this build.
  add_test(NAME package.find_package_consumer
           COMMAND ${CMAKE_COMMAND} -DTANDEM_BINARY_DIR=${PROJECT_BINARY_DIR}
                   -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/package_consumer
                   -DWORK_DIR=${PROJECT_BINARY_DIR}/package_test
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/package_consumer/run.cmake)
  set_tests_properties(package.find_package_consumer PROPERTIES TIMEOUT 600)
endif()

if(NOT TANDEM_SANITIZE AND TARGET tandem_cli)
  # Every command shown in README.md and docs/*.md code blocks that runs offline on bundled data
  # (tests/docs/run_doc_commands.sh: the skipped ones are listed there with their reasons).
  add_test(NAME docs.commands_run
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/docs/run_doc_commands.sh ${PROJECT_SOURCE_DIR} $<TARGET_FILE_DIR:tandem_cli>)
  set_tests_properties(docs.commands_run PROPERTIES TIMEOUT 600)
endif()

if(NOT TANDEM_SANITIZE)
  # The core on a Cortex-M4F: cross build (cmake/arm-none-eabi.cmake) + QEMU netduinoplus2, outputs
  # compared with the host float build (docs/firmware.md). Skipped (77) only without the cross tools.
  add_subdirectory(${PROJECT_SOURCE_DIR}/firmware/host ${PROJECT_BINARY_DIR}/firmware-host)
  add_test(NAME firmware.qemu_cortex_m4f_matches_host_float
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/firmware/run_firmware_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(firmware.qemu_cortex_m4f_matches_host_float PROPERTIES TIMEOUT 1200 SKIP_RETURN_CODE 77)
endif()
