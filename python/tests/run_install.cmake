# Installs the build into WORK_DIR/prefix and imports the installed module with PYTHON3 from
# outside the build tree, in isolated mode (no PYTHONPATH, no user site): the prefix's site
# directory (SITE_DIR, under the prefix when relative) added by site.addsitedir, as the
# interpreter adds its own. Also checks that SITE_DIR under the interpreter's own install prefix
# (Debian: /usr/local) is on its default sys.path.
file(REMOVE_RECURSE ${WORK_DIR})
file(MAKE_DIRECTORY ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BINARY_DIR} --prefix ${WORK_DIR}/prefix
                OUTPUT_QUIET RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "install failed: ${rc}")
endif()
if(IS_ABSOLUTE "${SITE_DIR}")
  set(site "${SITE_DIR}")
else()
  set(site "${WORK_DIR}/prefix/${SITE_DIR}")
endif()
file(GLOB modules "${site}/hyperfit*.so")
if(NOT modules)
  message(FATAL_ERROR "no hyperfit*.so installed in ${site}")
endif()
execute_process(COMMAND ${PYTHON3} -I ${SOURCE_DIR}/python/site_dir.py --on-path
                OUTPUT_VARIABLE default_site OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "${default_site} is not on ${PYTHON3}'s sys.path: installing there would not be imported")
endif()
set(script [=[
import site, sys
site.addsitedir(sys.argv[1])
import hyperfit
assert hyperfit.__file__.startswith(sys.argv[1]), hyperfit.__file__
r = hyperfit.solve_scenario(sys.argv[2] + "/scenarios/paper_2d.yaml", threads=1)
assert r.all_constraints_met, r.tip_error
print(hyperfit.__file__, "paper_2d shape rms", r.shape["rms"])
]=])
execute_process(COMMAND ${CMAKE_COMMAND} -E env --unset=PYTHONPATH ${PYTHON3} -I -c "${script}" ${site} ${SOURCE_DIR}
                WORKING_DIRECTORY ${WORK_DIR} OUTPUT_VARIABLE out ERROR_VARIABLE err RESULT_VARIABLE rc)
if(rc)
  message(FATAL_ERROR "the installed module does not import or solve (${rc}): ${out}${err}")
endif()
message(STATUS "installed module: ${out}(on the default path under ${default_site})")
