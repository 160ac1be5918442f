# The Python package `tandem` (docs/python.md): the pybind11 module tandem._tandem over the libraries,
# and the pure-Python parts (tandem/__init__.py, tandem/osl.py, the type stub). The build tree holds
# an importable package in ${PROJECT_BINARY_DIR}/python (PYTHONPATH=build/python); `cmake --install`
# puts it into the platform's Python path (TANDEM_PYTHON_INSTALL_DIR under the prefix).
#
# The interpreter: Python_EXECUTABLE if given, else the first python3 on PATH that imports numpy (a
# pyenv or venv python without numpy is skipped, so Debian's /usr/bin/python3 with python3-numpy is
# found behind it). The tests run with that interpreter (tests/CMakeLists.txt).

set(TANDEM_BUILD_PYTHON AUTO CACHE STRING
    "Build the Python module: AUTO (when pybind11 and a Python 3 with numpy are found; off under TANDEM_SANITIZE and TANDEM_FUZZ), ON or OFF")
set_property(CACHE TANDEM_BUILD_PYTHON PROPERTY STRINGS AUTO ON OFF)
if(TANDEM_BUILD_PYTHON STREQUAL "OFF" OR (TANDEM_BUILD_PYTHON STREQUAL "AUTO" AND (TANDEM_SANITIZE OR TANDEM_FUZZ)))
  message(STATUS "tandem: Python module not built (TANDEM_BUILD_PYTHON=${TANDEM_BUILD_PYTHON})")
  return()
endif()

function(tandem_python_has_numpy result candidate)
  execute_process(COMMAND "${candidate}" -c "import sys, numpy; sys.exit(0 if sys.version_info >= (3, 8) else 1)"
                  RESULT_VARIABLE rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT rc EQUAL 0)
    set(${result} FALSE PARENT_SCOPE)
  endif()
endfunction()
if(NOT Python_EXECUTABLE)
  find_program(TANDEM_PYTHON_WITH_NUMPY NAMES python3 python VALIDATOR tandem_python_has_numpy
               DOC "Python interpreter with numpy for the tandem module")
  if(TANDEM_PYTHON_WITH_NUMPY)
    set(Python_EXECUTABLE "${TANDEM_PYTHON_WITH_NUMPY}")
  endif()
endif()
find_package(Python 3.8 COMPONENTS Interpreter Development.Module QUIET)
set(_numpy TRUE)
if(Python_FOUND)
  tandem_python_has_numpy(_numpy "${Python_EXECUTABLE}")
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND OR NOT _numpy)
  if(TANDEM_BUILD_PYTHON STREQUAL "ON")
    message(FATAL_ERROR "tandem: TANDEM_BUILD_PYTHON=ON needs pybind11 and Python 3 development files with numpy "
                        "(Debian: pybind11-dev python3-dev python3-numpy; scripts/setup.sh)")
  endif()
  message(STATUS "tandem: pybind11 or a Python 3 with numpy not found, Python module not built")
  return()
endif()

set(TANDEM_PYTHON_BUILD_DIR ${PROJECT_BINARY_DIR}/python)
set(TANDEM_PYTHON_EXECUTABLE "${Python_EXECUTABLE}" PARENT_SCOPE)

# Where `cmake --install` puts the package, relative to the prefix. Debian's interpreter reads
# /usr/lib/python3/dist-packages (prefix /usr) and <prefix>/lib/python3.X/dist-packages (/usr/local);
# other interpreters their site-packages (the posix_prefix scheme).
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
          "import sys, sysconfig\nv = sysconfig.get_config_var('py_version_short')\nif 'deb_system' in sysconfig.get_scheme_names():\n    print('lib/python3/dist-packages' if sys.argv[1] == '/usr' else 'lib/python' + v + '/dist-packages')\nelse:\n    import os\n    print(os.path.relpath(sysconfig.get_path('platlib', 'posix_prefix', vars={'base': '/P', 'platbase': '/P'}), '/P'))"
          "${CMAKE_INSTALL_PREFIX}"
  OUTPUT_VARIABLE _tandem_py_dir OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _rc)
if(NOT _rc EQUAL 0 OR _tandem_py_dir STREQUAL "")
  set(_tandem_py_dir "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/site-packages")
endif()
set(TANDEM_PYTHON_INSTALL_DIR "${_tandem_py_dir}" CACHE STRING
    "Folder (relative to the install prefix) that receives the Python package tandem")

file(GLOB TANDEM_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
pybind11_add_module(tandem_python MODULE NO_EXTRAS ${TANDEM_PYTHON_SOURCES})
set_target_properties(tandem_python PROPERTIES OUTPUT_NAME _tandem LIBRARY_OUTPUT_DIRECTORY ${TANDEM_PYTHON_BUILD_DIR}/tandem)
target_link_libraries(tandem_python PRIVATE tandem_eval tandem_runtime tandem_sim tandem_io tandem_fit tandem_core
                                            tandem_warnings)
target_compile_definitions(tandem_python PRIVATE TANDEM_VERSION="${PROJECT_VERSION}")
# the static libraries inside stay private (no symbol clashes with other extension modules)
target_link_options(tandem_python PRIVATE -Wl,--exclude-libs,ALL)

# The pure-Python files next to the module, copied at build time (so an edit needs no re-configure).
set(TANDEM_PYTHON_FILES __init__.py __init__.pyi osl.py py.typed)
set(_outs)
foreach(f ${TANDEM_PYTHON_FILES})
  add_custom_command(OUTPUT ${TANDEM_PYTHON_BUILD_DIR}/tandem/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/tandem/${f}
                             ${TANDEM_PYTHON_BUILD_DIR}/tandem/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tandem/${f} VERBATIM)
  list(APPEND _outs ${TANDEM_PYTHON_BUILD_DIR}/tandem/${f})
endforeach()
# Where the package finds the parameter files: the source tree from the build tree, <prefix>/share/tandem
# (relative to the installed package) after an install.
file(RELATIVE_PATH _share_rel /P/${TANDEM_PYTHON_INSTALL_DIR}/tandem /P/${CMAKE_INSTALL_DATADIR}/tandem)
file(CONFIGURE OUTPUT ${TANDEM_PYTHON_BUILD_DIR}/tandem/_location.py
     CONTENT "# Generated by python/CMakeLists.txt: where this build of tandem finds its parameter files.\nSOURCE_DIR = \"${PROJECT_SOURCE_DIR}\"\nSHARE_DIR = None\n")
file(CONFIGURE OUTPUT ${TANDEM_PYTHON_BUILD_DIR}/install/_location.py
     CONTENT "# Generated by python/CMakeLists.txt: an installed tandem finds its parameter files in <prefix>/share/tandem.\nSOURCE_DIR = None\nSHARE_DIR = \"${_share_rel}\"\n")
add_custom_target(tandem_python_files ALL DEPENDS ${_outs})
add_dependencies(tandem_python tandem_python_files)

install(TARGETS tandem_python LIBRARY DESTINATION ${TANDEM_PYTHON_INSTALL_DIR}/tandem)
foreach(f ${TANDEM_PYTHON_FILES})
  install(FILES tandem/${f} DESTINATION ${TANDEM_PYTHON_INSTALL_DIR}/tandem)
endforeach()
install(FILES ${TANDEM_PYTHON_BUILD_DIR}/install/_location.py DESTINATION ${TANDEM_PYTHON_INSTALL_DIR}/tandem)
message(STATUS "tandem: Python module with ${Python_EXECUTABLE} (${Python_VERSION}), pybind11 ${pybind11_VERSION}; "
               "PYTHONPATH=${TANDEM_PYTHON_BUILD_DIR}; installs to <prefix>/${TANDEM_PYTHON_INSTALL_DIR}")
