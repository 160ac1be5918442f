# libFuzzer targets for every reader of tandem (fuzz/README.md). Configured with clang and
# -DTANDEM_FUZZ=ON (the Makefile's build-fuzz: `make test-fuzz`, `make fuzz`); the whole build then
# carries -fsanitize=fuzzer-no-link,address,undefined, the targets link -fsanitize=fuzzer.
set(TANDEM_FUZZ_SECONDS 3 CACHE STRING "Seconds of fuzzing per target in the ctest step (make test)")

set(_seeds ${PROJECT_BINARY_DIR}/fuzz_seeds)
# The seed corpus: the bundled files of each kind, plus generated ones (fuzz_make_seeds).
function(tandem_fuzz_seeds name)
  file(MAKE_DIRECTORY ${_seeds}/${name})
  foreach(pattern IN LISTS ARGN)
    file(GLOB _files CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/${pattern})
    if(_files)
      file(COPY ${_files} DESTINATION ${_seeds}/${name})
    endif()
  endforeach()
endfunction()
tandem_fuzz_seeds(csv data/btk_plugingait/*.csv)
tandem_fuzz_seeds(opensim data/schreiber2019_subset/*_ik.mot)
tandem_fuzz_seeds(c3d data/c3d_samples/MyCube.c3d data/c3d_samples/MACsample.c3d  # small ones: fast executions
                  data/schreiber2019_subset/2014001_C4_05.c3d)  # a marker trial: the marker path
tandem_fuzz_seeds(column_map data/btk_plugingait/*map*.json data/schreiber2019_subset/*map*.json)
tandem_fuzz_seeds(params params/clme/*.json params/mlcm/*.json params/fsm/*.json)
tandem_fuzz_seeds(supervisor params/supervisor/*.json)
tandem_fuzz_seeds(manifest data/schreiber2019_subset/manifest*.json)
tandem_fuzz_seeds(run_log)
tandem_fuzz_seeds(run_record)

# read_log() and write_log() live in src/runtime/log.cpp: compiled in here, not the whole runtime.
set(_log_src ${PROJECT_SOURCE_DIR}/src/runtime/log.cpp)
add_executable(tandem_fuzz_make_seeds fuzz_make_seeds.cpp ${_log_src})
target_link_libraries(tandem_fuzz_make_seeds PRIVATE tandem_io Threads::Threads)

add_custom_target(tandem_fuzz)
add_dependencies(tandem_fuzz tandem_fuzz_make_seeds)
add_test(NAME fuzz.make_seeds COMMAND tandem_fuzz_make_seeds ${_seeds})
set_tests_properties(fuzz.make_seeds PROPERTIES FIXTURES_SETUP fuzz_seeds LABELS fuzz)

foreach(name csv opensim c3d column_map params supervisor manifest run_log run_record)
  set(_srcs fuzz_${name}.cpp)
  if(name STREQUAL "run_log")
    list(APPEND _srcs ${_log_src})
  endif()
  add_executable(fuzz_${name} ${_srcs})
  target_link_libraries(fuzz_${name} PRIVATE tandem_io Threads::Threads)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(tandem_fuzz fuzz_${name})
  add_test(NAME fuzz.${name}
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh $<TARGET_FILE:fuzz_${name}> ${TANDEM_FUZZ_SECONDS}
                   ${_seeds}/${name} ${PROJECT_BINARY_DIR}/fuzz_work/${name})
  set_tests_properties(fuzz.${name} PROPERTIES FIXTURES_REQUIRED fuzz_seeds LABELS fuzz TIMEOUT 3600)
endforeach()
