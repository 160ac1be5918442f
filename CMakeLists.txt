cmake_minimum_required(VERSION 3.25)
project(tandem VERSION 0.1.0 LANGUAGES C CXX)

# ---- options -------------------------------------------------------------------------------
option(TANDEM_BUILD_APPS "Build the tandem command-line program" ON)
option(TANDEM_BUILD_TESTS "Build the test suite" ON)
option(TANDEM_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(TANDEM_WERROR "Treat warnings as errors" OFF)
option(TANDEM_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(TANDEM_CORE_ONLY "Build only the real-time core (cross builds)" OFF)
option(TANDEM_FUZZ "Build the libFuzzer targets of fuzz/ (clang only; implies ASan + UBSan)" OFF)
set(TANDEM_SCALAR "double" CACHE STRING "Default scalar of tandem::Scalar (float or double); the core is always built for both")
set_property(CACHE TANDEM_SCALAR PROPERTY STRINGS float double)
if(NOT TANDEM_SCALAR MATCHES "^(float|double)$")
  message(FATAL_ERROR "TANDEM_SCALAR must be float or double, got '${TANDEM_SCALAR}'")
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_CROSSCOMPILING)  # bare-metal images (cmake/arm-none-eabi.cmake) are linked at fixed addresses
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# Warnings for every tandem target (not for third-party headers: they are SYSTEM includes).
add_library(tandem_warnings INTERFACE)
target_compile_options(tandem_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor
                                                 -Wold-style-cast -Wcast-align -Woverloaded-virtual
                                                 -Wdouble-promotion -Wformat=2)
# GCC 12 reports false positives inside Eigen's inlined SIMD loads of fixed-max-size objects
# (-Warray-bounds, -Wmaybe-uninitialized, -Wstringop-overflow at -O3); they cannot be silenced per header.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(tandem_warnings INTERFACE -Wno-array-bounds -Wno-maybe-uninitialized -Wno-stringop-overflow)
endif()
if(TANDEM_WERROR)
  target_compile_options(tandem_warnings INTERFACE -Werror)
endif()
if(TANDEM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TANDEM_FUZZ needs clang (libFuzzer): configure with CC=clang CXX=clang++ (Debian: clang)")
  endif()
  # every library is instrumented for the fuzzer's coverage; only the fuzz targets link its main
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize=vptr -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize=vptr)
endif()
if(TANDEM_SANITIZE)
  # -fno-sanitize=vptr: UBSan's dynamic-type check needs RTTI, which the real-time core is built without.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize=vptr -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize=vptr)
endif()

# ---- tandem::core: the real-time core (Eigen only, freestanding conventions) ----------------
file(GLOB TANDEM_CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/core/*.cpp)
add_library(tandem_core STATIC ${TANDEM_CORE_SOURCES})
add_library(tandem::core ALIAS tandem_core)
set_target_properties(tandem_core PROPERTIES EXPORT_NAME core OUTPUT_NAME tandem_core)
target_include_directories(tandem_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
                                              $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(tandem_core PUBLIC Eigen3::Eigen PRIVATE $<BUILD_INTERFACE:tandem_warnings>)
# No exceptions, no RTTI in the core itself; Eigen must not throw or print either.
target_compile_options(tandem_core PRIVATE -fno-exceptions -fno-rtti)
target_compile_definitions(tandem_core PUBLIC EIGEN_NO_IO EIGEN_MPL2_ONLY
                                           $<$<STREQUAL:${TANDEM_SCALAR},float>:TANDEM_SCALAR_FLOAT>)
install(DIRECTORY include/tandem/core DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tandem)
set(TANDEM_EXPORTED_TARGETS tandem_core)

if(NOT TANDEM_CORE_ONLY)
  find_package(nlohmann_json 3 REQUIRED)

  # ---- tandem::fit: training (BLUE regression, lag search, least squares) ------------------
  file(GLOB TANDEM_FIT_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/fit/*.cpp)
  add_library(tandem_fit STATIC ${TANDEM_FIT_SOURCES})
  add_library(tandem::fit ALIAS tandem_fit)
  set_target_properties(tandem_fit PROPERTIES EXPORT_NAME fit)
  target_link_libraries(tandem_fit PUBLIC tandem_core PRIVATE $<BUILD_INTERFACE:tandem_warnings>)

  # ---- tandem::io: parameter files and gait data readers -----------------------------------
  file(GLOB TANDEM_IO_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/io/*.cpp)
  add_library(tandem_io STATIC ${TANDEM_IO_SOURCES})
  add_library(tandem::io ALIAS tandem_io)
  set_target_properties(tandem_io PROPERTIES EXPORT_NAME io)
  target_link_libraries(tandem_io PUBLIC tandem_core tandem_fit PRIVATE nlohmann_json::nlohmann_json
                                                                       $<BUILD_INTERFACE:tandem_warnings>)
  install(DIRECTORY include/tandem/fit include/tandem/io DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tandem)
  list(APPEND TANDEM_EXPORTED_TARGETS tandem_fit tandem_io)

  # ---- tandem::eval / tandem::sim / tandem::runtime (later issues add sources here) ----------
  find_package(Threads REQUIRED)
  foreach(lib eval sim runtime)
    file(GLOB _srcs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${lib}/*.cpp)
    if(_srcs)
      add_library(tandem_${lib} STATIC ${_srcs})
      add_library(tandem::${lib} ALIAS tandem_${lib})
      set_target_properties(tandem_${lib} PROPERTIES EXPORT_NAME ${lib})
      target_link_libraries(tandem_${lib} PUBLIC tandem_core tandem_io PRIVATE $<BUILD_INTERFACE:tandem_warnings>)
      if(lib STREQUAL "eval")
        # the jobs' results and the fault summaries are JSON (nlohmann::json in eval_job.hpp, fault_summary.hpp)
        target_link_libraries(tandem_eval PUBLIC nlohmann_json::nlohmann_json)
      endif()
      if(lib STREQUAL "sim" AND TARGET tandem_eval)
        target_link_libraries(tandem_sim PUBLIC tandem_eval)
      endif()
      if(lib STREQUAL "runtime")
        # not real-time core: threads, POSIX clocks; the loop, the log, the HAL, `tandem run` and the
        # simulation job (sim_job.hpp: a controller stack against the simulated plant)
        target_link_libraries(tandem_runtime PUBLIC tandem_sim Threads::Threads nlohmann_json::nlohmann_json)
      endif()
      if(EXISTS ${PROJECT_SOURCE_DIR}/include/tandem/${lib})
        # walker.hpp and walker_job.hpp belong to tandem::sim_mujoco, which is not installed (below)
        install(DIRECTORY include/tandem/${lib} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tandem
                PATTERN "walker.hpp" EXCLUDE PATTERN "walker_job.hpp" EXCLUDE)
      endif()
      list(APPEND TANDEM_EXPORTED_TARGETS tandem_${lib})
    endif()
  endforeach()

  # ---- tandem::sim_mujoco: the level-2 planar walker, only when MuJoCo is found ---------------
  # Debian's mujoco CMake config needs libqhull-dev and libgl-dev (scripts/setup.sh). Built for the
  # tests, benchmarks and apps of this tree only: not installed, not in the exported package (so
  # find_package(tandem) never needs MuJoCo).
  find_package(mujoco CONFIG QUIET)
  if(mujoco_FOUND AND TARGET tandem_runtime)
    file(GLOB TANDEM_SIM_MUJOCO_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/sim_mujoco/*.cpp)
    add_library(tandem_sim_mujoco STATIC ${TANDEM_SIM_MUJOCO_SOURCES})
    add_library(tandem::sim_mujoco ALIAS tandem_sim_mujoco)
    # walker_job.cpp: level 2 of runtime::run_sim_job (registered with runtime::set_level2_job)
    target_link_libraries(tandem_sim_mujoco PUBLIC tandem_sim tandem_runtime PRIVATE mujoco::mujoco
                                                   $<BUILD_INTERFACE:tandem_warnings>)
    message(STATUS "tandem: MuJoCo ${mujoco_VERSION} found, building tandem::sim_mujoco (level-2 walker)")
  else()
    message(STATUS "tandem: MuJoCo not found, tandem::sim_mujoco (level-2 walker) not built")
  endif()

  if(TANDEM_BUILD_APPS)
    find_package(CLI11 REQUIRED)
    file(GLOB TANDEM_APP_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/apps/tandem/*.cpp)
    add_executable(tandem_cli ${TANDEM_APP_SOURCES})
    set_target_properties(tandem_cli PROPERTIES OUTPUT_NAME tandem RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
    target_link_libraries(tandem_cli PRIVATE ${TANDEM_EXPORTED_TARGETS} CLI11::CLI11 nlohmann_json::nlohmann_json
                                             tandem_warnings)
    # where preset: and data: names resolve (apps/tandem/resources.cpp): the source tree when the
    # program runs from this build folder, else the install's share/tandem, found relative to the
    # installed program (an install moved to another prefix still finds its files)
    file(RELATIVE_PATH _tandem_data_rel ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/tandem)
    target_compile_definitions(tandem_cli PRIVATE TANDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                  TANDEM_BINARY_DIR="${PROJECT_BINARY_DIR}"
                                                  TANDEM_INSTALL_DATA_DIR="${CMAKE_INSTALL_FULL_DATADIR}/tandem"
                                                  TANDEM_INSTALL_DATA_REL="${_tandem_data_rel}")
    if(TARGET tandem_sim_mujoco)
      # `tandem sim --level 2`: the MuJoCo walker (the installed program then needs libmujoco at run time)
      target_link_libraries(tandem_cli PRIVATE tandem_sim_mujoco)
      target_compile_definitions(tandem_cli PRIVATE TANDEM_HAVE_MUJOCO=1)
    endif()
    install(TARGETS tandem_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  endif()

  # ---- C ABI: libtandem_capi.so (controller + supervisor behind extern "C", plain structs) ----
  if(TARGET tandem_runtime)
    add_library(tandem_capi SHARED src/capi/capi.cpp)
    target_include_directories(tandem_capi PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>)
    target_link_libraries(tandem_capi PRIVATE tandem_runtime $<BUILD_INTERFACE:tandem_warnings>)
    set_target_properties(tandem_capi PROPERTIES C_VISIBILITY_PRESET hidden CXX_VISIBILITY_PRESET hidden
                                                 VISIBILITY_INLINES_HIDDEN ON)
    target_compile_definitions(tandem_capi PRIVATE TANDEM_CAPI_BUILD)
    # only the tandem_* C functions are exported; the static libraries inside stay private
    target_link_options(tandem_capi PRIVATE -Wl,--exclude-libs,ALL)
    install(TARGETS tandem_capi LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
    install(FILES include/tandem/capi/tandem.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tandem/capi)
    # the C example (examples/capi): a plain C program against the shared library
    add_executable(tandem_capi_example examples/capi/example.c)
    target_link_libraries(tandem_capi_example PRIVATE tandem_capi m)
    target_compile_options(tandem_capi_example PRIVATE -Wall -Wextra -Wpedantic $<$<BOOL:${TANDEM_WERROR}>:-Werror>)
    set_target_properties(tandem_capi_example PROPERTIES C_STANDARD 99 C_STANDARD_REQUIRED ON
                                                         RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
    # installed: the examples (C and ctypes) and a pkg-config file, so a C or ctypes user needs nothing
    # from the source tree: cc example.c $(pkg-config --cflags --libs tandem_capi)
    install(FILES examples/capi/example.c examples/capi/osl_controller.py
            DESTINATION ${CMAKE_INSTALL_DATADIR}/tandem/examples/capi)
    file(RELATIVE_PATH TANDEM_PC_PREFIX_REL /P/${CMAKE_INSTALL_LIBDIR}/pkgconfig /P)  # relocatable: ${pcfiledir}/../..
    configure_file(cmake/tandem_capi.pc.in ${PROJECT_BINARY_DIR}/tandem_capi.pc @ONLY)
    install(FILES ${PROJECT_BINARY_DIR}/tandem_capi.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
  endif()

  install(DIRECTORY params/ DESTINATION ${CMAKE_INSTALL_DATADIR}/tandem/params)
  install(DIRECTORY data/ DESTINATION ${CMAKE_INSTALL_DATADIR}/tandem/data)
  install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DATADIR}/tandem/docs)
  install(FILES README.md CHANGELOG.md DESTINATION ${CMAKE_INSTALL_DATADIR}/tandem)

  # ---- the Python package `tandem` (pybind11; python/CMakeLists.txt, docs/python.md) ------------
  if(TARGET tandem_runtime AND TARGET tandem_eval)
    add_subdirectory(python)
  endif()
endif()

# ---- package export: find_package(tandem) -------------------------------------------------
install(TARGETS ${TANDEM_EXPORTED_TARGETS} EXPORT tandemTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(EXPORT tandemTargets NAMESPACE tandem:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tandem)
include(CMakePackageConfigHelpers)
set(TANDEM_DATA_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/tandem)  # presets, bundled data, docs: tandem_DATA_DIR
configure_package_config_file(cmake/tandemConfig.cmake.in ${PROJECT_BINARY_DIR}/tandemConfig.cmake
                              INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tandem
                              PATH_VARS TANDEM_DATA_INSTALL_DIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/tandemConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${PROJECT_BINARY_DIR}/tandemConfig.cmake ${PROJECT_BINARY_DIR}/tandemConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tandem)

if(NOT TANDEM_CORE_ONLY AND TANDEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TANDEM_FUZZ AND NOT TANDEM_CORE_ONLY)
  enable_testing()
  add_subdirectory(fuzz)
endif()
if(NOT TANDEM_CORE_ONLY AND TANDEM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
