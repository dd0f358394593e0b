# The Python module `import hyperfit` (pybind11): build/python/hyperfit*.so, installed into the
# interpreter's site directory under the install prefix, and its pytest suite.
# Built when pybind11 and the Debian interpreter (HYPERFIT_PYTHON, default /usr/bin/python3,
# its development headers) are found; never in sanitizer or fuzzing builds.
set(HYPERFIT_PYTHON "/usr/bin/python3" CACHE FILEPATH "Python interpreter the hyperfit module is built for")

if(HYPERFIT_SANITIZE OR HYPERFIT_FUZZ)
  message(STATUS "hyperfit Python module: not built with HYPERFIT_SANITIZE/HYPERFIT_FUZZ "
                 "(a sanitized extension needs the sanitizer runtime preloaded into the interpreter)")
  return()
endif()
if(NOT EXISTS "${HYPERFIT_PYTHON}")
  message(STATUS "hyperfit Python module: not built: no interpreter at ${HYPERFIT_PYTHON} (set HYPERFIT_PYTHON)")
  return()
endif()

set(Python3_EXECUTABLE "${HYPERFIT_PYTHON}")
if(CMAKE_VERSION VERSION_LESS 3.18)
  find_package(Python3 COMPONENTS Interpreter Development QUIET)
else()
  find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
endif()
if(NOT Python3_FOUND)
  message(STATUS "hyperfit Python module: not built: the development files of ${HYPERFIT_PYTHON} are missing "
                 "(Debian: apt-get install python3-dev)")
  return()
endif()
find_package(pybind11 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "hyperfit Python module: not built: pybind11 not found (Debian: apt-get install pybind11-dev)")
  return()
endif()
foreach(_mod numpy pytest)
  execute_process(COMMAND "${Python3_EXECUTABLE}" -c "import ${_mod}" RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
  if(NOT _rc EQUAL 0)
    message(WARNING "hyperfit Python module: ${Python3_EXECUTABLE} cannot import ${_mod} "
                    "(Debian: apt-get install python3-${_mod}); the module needs numpy, its tests pytest")
  endif()
endforeach()
message(STATUS "hyperfit Python module: building for ${Python3_EXECUTABLE} ${Python3_VERSION} with pybind11 ${pybind11_VERSION}")

# the solve and the run the CLI runs (LoadProblem, SolveProblem, SolveJson, RunCommand) are in
# src/app/commands.cc and run_command.cc: the module compiles the same sources as the app
# (src/app/CMakeLists.txt), so both run one function; mpi_app.cc without MPI (--mpi is the CLI's)
set(HYPERFIT_PY_SOURCES hyperfit_py.cc ${PROJECT_SOURCE_DIR}/src/app/commands.cc ${PROJECT_SOURCE_DIR}/src/app/mpi_app.cc)
if(TARGET hyperfit_sim)
  list(APPEND HYPERFIT_PY_SOURCES ${PROJECT_SOURCE_DIR}/src/app/run_command.cc)
endif()
# no LTO: the static libraries are not LTO objects, and the link would say so
set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
pybind11_add_module(hyperfit_python MODULE ${HYPERFIT_PY_SOURCES})
set_target_properties(hyperfit_python PROPERTIES OUTPUT_NAME hyperfit
                                                 LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
target_link_libraries(hyperfit_python PRIVATE hyperfit hyperfit_io hyperfit_warnings)
target_include_directories(hyperfit_python PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_definitions(hyperfit_python PRIVATE HYPERFIT_VERSION="${PROJECT_VERSION}")
# the static libraries' symbols stay inside the module
target_link_options(hyperfit_python PRIVATE -Wl,--exclude-libs,ALL)
if(TARGET hyperfit_sim)
  target_link_libraries(hyperfit_python PRIVATE hyperfit_sim)
  target_compile_definitions(hyperfit_python PRIVATE HYPERFIT_HAVE_SIM=1)
endif()

# `cmake --install` puts the module where the interpreter imports it from for that prefix: the
# interpreter's own platlib for its local prefix, relative (Debian: lib/python3.X/dist-packages,
# on sys.path for /usr/local; elsewhere lib/python3.X/site-packages), as Pinocchio and PyKDL do
execute_process(COMMAND "${Python3_EXECUTABLE}" "${CMAKE_CURRENT_SOURCE_DIR}/site_dir.py"
                OUTPUT_VARIABLE _site_dir OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _rc)
if(NOT _rc EQUAL 0 OR _site_dir STREQUAL "")
  set(_site_dir "lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/site-packages")
endif()
set(HYPERFIT_PYTHON_INSTALL_DIR "${_site_dir}" CACHE PATH
    "Where `cmake --install` puts the hyperfit module (relative: under the install prefix)")
install(TARGETS hyperfit_python LIBRARY DESTINATION "${HYPERFIT_PYTHON_INSTALL_DIR}" COMPONENT python)
message(STATUS "hyperfit Python module: installs into <prefix>/${HYPERFIT_PYTHON_INSTALL_DIR}")

if(HYPERFIT_BUILD_TESTS)
  set(_cli "")
  if(TARGET hyperfit_app)
    set(_cli "$<TARGET_FILE:hyperfit_app>")
  endif()
  add_test(NAME python_module
           COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python PYTHONDONTWRITEBYTECODE=1
                   HYPERFIT_SOURCE_DIR=${PROJECT_SOURCE_DIR} HYPERFIT_CLI=${_cli}
                   ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(python_module PROPERTIES TIMEOUT 900)
  # `cmake --install` into a fresh prefix: Debian's interpreter imports the installed module from
  # that prefix's site directory, with no PYTHONPATH and away from the build tree
  add_test(NAME python_install
           COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
                   -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/python_install -DPYTHON3=${Python3_EXECUTABLE}
                   -DSITE_DIR=${HYPERFIT_PYTHON_INSTALL_DIR}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_install.cmake)
  set_tests_properties(python_install PROPERTIES TIMEOUT 600)
endif()
