# Host side of the firmware check (docs/firmware.md), added by tests/CMakeLists.txt:
#  - tandem_fwgen: parameter files + recorded stream -> C++ data sources for the firmware table;
#  - the data sources: fw_data_all.cpp (every controller), fw_data_none.cpp (no controller: the
#    baseline of the size report) and fw_data_<variant>.cpp (one controller each);
#  - tandem_fwref: the same run loop and table on the host in float, and the comparison.
include(${PROJECT_SOURCE_DIR}/firmware/controllers.cmake)

add_executable(tandem_fwgen fwgen.cpp)
target_link_libraries(tandem_fwgen PRIVATE tandem_io tandem_warnings)

set(_deps ${PROJECT_SOURCE_DIR}/${TANDEM_FW_INPUT} ${PROJECT_SOURCE_DIR}/${TANDEM_FW_EVENTS}
          ${PROJECT_SOURCE_DIR}/${TANDEM_FW_LOAD_PROFILE})
set(_gen $<TARGET_FILE:tandem_fwgen> --root ${PROJECT_SOURCE_DIR} --input ${TANDEM_FW_INPUT} --events ${TANDEM_FW_EVENTS}
         --load-profile ${TANDEM_FW_LOAD_PROFILE} --load-stance ${TANDEM_FW_LOAD_STANCE})
set(_outputs)
function(_tandem_fw_data name)
  set(_out ${CMAKE_CURRENT_BINARY_DIR}/fw_data_${name}.cpp)
  set(_abs)
  foreach(p ${ARGN})
    tandem_fw_entry_files(_files ${PROJECT_SOURCE_DIR} ${p})
    list(APPEND _abs ${_files})
  endforeach()
  add_custom_command(OUTPUT ${_out} COMMAND ${_gen} --out ${_out} ${ARGN}
                     DEPENDS tandem_fwgen ${_deps} ${_abs} COMMENT "tandem_fwgen: fw_data_${name}.cpp" VERBATIM)
  set(_outputs ${_outputs} ${_out} PARENT_SCOPE)
endfunction()
_tandem_fw_data(all ${TANDEM_FW_PARAMS})
_tandem_fw_data(none)
set(_variants)
foreach(p ${TANDEM_FW_SIZE_VARIANTS})
  tandem_fw_variant_name(v ${p})
  if(NOT v IN_LIST _variants)  # (one size variant per distinct entry)
    list(APPEND _variants ${v})
    _tandem_fw_data(${v} ${p})
  endif()
endforeach()
add_custom_target(tandem_fw_data ALL DEPENDS ${_outputs})

add_executable(tandem_fwref fwref_main.cpp ../run.cpp ${CMAKE_CURRENT_BINARY_DIR}/fw_data_all.cpp)
target_include_directories(tandem_fwref PRIVATE ${PROJECT_SOURCE_DIR}/firmware)
target_link_libraries(tandem_fwref PRIVATE tandem_core tandem_io tandem_warnings)
add_dependencies(tandem_fwref tandem_fw_data)
