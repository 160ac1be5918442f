# Cortex-M4F firmware image for QEMU's netduinoplus2 (STM32F405): the tandem core (float) running the
# generated controller table over a recorded stream (docs/firmware.md). Cross build only:
#   cmake -S firmware -B build-arm -G Ninja --toolchain cmake/arm-none-eabi.cmake \
#         -DTANDEM_FW_DATA_DIR=<host build>/firmware-host
# TANDEM_FW_DATA_DIR holds the fw_data_*.cpp sources that the host build's tandem_fwgen wrote.
cmake_minimum_required(VERSION 3.25)
project(tandem_firmware LANGUAGES C CXX ASM)

if(NOT CMAKE_CROSSCOMPILING)
  message(FATAL_ERROR "firmware/: configure with --toolchain cmake/arm-none-eabi.cmake")
endif()
set(TANDEM_FW_DATA_DIR "" CACHE PATH "Directory with the generated fw_data_*.cpp (host build's firmware-host)")
if(NOT EXISTS ${TANDEM_FW_DATA_DIR}/fw_data_all.cpp)
  message(FATAL_ERROR "TANDEM_FW_DATA_DIR=${TANDEM_FW_DATA_DIR}: no fw_data_all.cpp (build the host target tandem_fw_data first)")
endif()

# GCC contracts a*b+c into the M4F's fused VFMA by default (-ffp-contract=fast), which rounds once
# instead of twice: results then differ from the x86-64 host build by a few ulp. "off" gives the host's
# rounding exactly (the bit-identity check of tests/firmware/run_firmware_test.sh).
set(TANDEM_FW_FP_CONTRACT "" CACHE STRING "-ffp-contract for the image and the core (empty: GCC default, fast)")
if(NOT TANDEM_FW_FP_CONTRACT STREQUAL "")  # (a plain if() would read "off" as false)
  add_compile_options(-ffp-contract=${TANDEM_FW_FP_CONTRACT})
endif()

# Where the params' derived fields come from (docs/firmware.md): OFF (default) = precomputed on the
# host by the same configure() (the generated source writes them); ON = configure() runs on the
# target (validation + derivation; for CLME the Riccati iteration in soft double: about 17 KiB flash).
option(TANDEM_FW_CONFIGURE_ON_TARGET "Run the params' configure() on the target" OFF)
# newlib-nano (--specs=nano.specs, with rdimon semihosting): smaller printf/stdio in the harness.
option(TANDEM_FW_NANO "Link newlib-nano" ON)

# The core, exactly as the host builds it, with only the core enabled.
set(TANDEM_CORE_ONLY ON CACHE BOOL "" FORCE)
add_subdirectory(${CMAKE_CURRENT_SOURCE_DIR}/.. tandem)
include(${CMAKE_CURRENT_SOURCE_DIR}/controllers.cmake)

# Harness: start-up, run loop, semihosting output (newlib rdimon). Linked into every image.
# (startup.c is C: the project's C++ warning set does not apply to it.)
add_library(tandem_fw_startup OBJECT startup.c)
target_compile_options(tandem_fw_startup PRIVATE -Wall -Wextra -Wpedantic $<$<BOOL:${TANDEM_WERROR}>:-Werror>)
add_library(tandem_fw_harness STATIC run.cpp main_target.cpp $<TARGET_OBJECTS:tandem_fw_startup>)
target_include_directories(tandem_fw_harness PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tandem_fw_harness PUBLIC tandem_core PRIVATE tandem_warnings)

set(_ld ${CMAKE_CURRENT_SOURCE_DIR}/stm32f405.ld)
set(_specs --specs=rdimon.specs)
if(TANDEM_FW_NANO)
  set(_specs --specs=nano.specs --specs=rdimon.specs)
endif()
function(tandem_fw_image name data)
  add_executable(${name} ${data})
  target_compile_definitions(${name} PRIVATE TANDEM_FW_CONFIGURE_ON_TARGET=$<BOOL:${TANDEM_FW_CONFIGURE_ON_TARGET}>)
  set_target_properties(${name} PROPERTIES SUFFIX .elf LINK_DEPENDS ${_ld})
  target_link_libraries(${name} PRIVATE tandem_fw_harness tandem_core tandem_warnings)
  target_link_options(${name} PRIVATE -T${_ld} ${_specs} -Wl,-Map=$<TARGET_FILE_DIR:${name}>/${name}.map
                      -Wl,--print-memory-usage -Wl,--wrap=malloc)
  add_custom_command(TARGET ${name} POST_BUILD COMMAND ${CMAKE_SIZE} -A $<TARGET_FILE:${name}>
                     > $<TARGET_FILE_DIR:${name}>/${name}.size VERBATIM)
endfunction()

tandem_fw_image(tandem_fw ${TANDEM_FW_DATA_DIR}/fw_data_all.cpp)        # what the test runs
tandem_fw_image(tandem_fw_none ${TANDEM_FW_DATA_DIR}/fw_data_none.cpp)  # size baseline: no controller
set(_variants)
foreach(p ${TANDEM_FW_SIZE_VARIANTS})
  tandem_fw_variant_name(v ${p})
  if(NOT v IN_LIST _variants)
    list(APPEND _variants ${v})
    tandem_fw_image(tandem_fw_${v} ${TANDEM_FW_DATA_DIR}/fw_data_${v}.cpp)
  endif()
endforeach()
