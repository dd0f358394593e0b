find_package(GTest REQUIRED)
include(GoogleTest)

# every test gets the source dir, to find models/ and scenarios/
function(hyperfit_test name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest_main hyperfit_warnings)
  target_compile_definitions(${name} PRIVATE HYPERFIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             HYPERFIT_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

hyperfit_test(kinematics_test hyperfit)
hyperfit_test(generator_test hyperfit)
hyperfit_test(curve_test hyperfit)
hyperfit_test(scheme_test hyperfit)
hyperfit_test(task_test hyperfit)
hyperfit_test(degenerate_test hyperfit)
hyperfit_test(scenario_test hyperfit hyperfit_io)
hyperfit_test(motion_test hyperfit hyperfit_io)
if(TARGET hyperfit_render AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render_test.cc)
  hyperfit_test(render_test hyperfit_render)
endif()
if(TARGET hyperfit_sim AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sim_test.cc)
  hyperfit_test(sim_test hyperfit_sim)
endif()

# the bad-input corpus and the command-line contract, run against the real binary
if(TARGET hyperfit_app)
  add_test(NAME bad_input_corpus COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs/run_corpus.sh $<TARGET_FILE:hyperfit_app>
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/bad_inputs)
endif()

# `hyperfit run` on a shipped scenario exits 0 and `hyperfit compare` finds its summary equal to
# the committed one (scripts/run.sh regenerates renders/)
if(TARGET hyperfit_app AND TARGET hyperfit_sim)
  add_test(NAME cli_run_compare_paper_2d
           COMMAND sh -c "rm -rf run_paper_2d && $<TARGET_FILE:hyperfit_app> run ${PROJECT_SOURCE_DIR}/scenarios/paper_2d.yaml --no-render --out run_paper_2d && $<TARGET_FILE:hyperfit_app> compare ${PROJECT_SOURCE_DIR}/renders/paper_2d/summary.json run_paper_2d/summary.json --tol 1e-6"
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endif()

# fuzz bodies replayed over their seeds and kept crash inputs (libFuzzer binaries: HYPERFIT_FUZZ)
add_subdirectory(fuzz)

# the installed package works for a consumer project: the README's C++ example
if(TARGET hyperfit_app)
  add_test(NAME install_consumer COMMAND ${CMAKE_COMMAND}
           -DSOURCE_DIR=${PROJECT_SOURCE_DIR} -DBINARY_DIR=${PROJECT_BINARY_DIR}
           -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/install_consumer
           -DHYPERFIT=$<TARGET_FILE:hyperfit_app> -DPYTHON3=/usr/bin/python3
           -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer.cmake)
  set_tests_properties(install_consumer PROPERTIES TIMEOUT 600)
endif()

find_program(PYTHON3 python3)
# hyperfit study: deterministic whatever the job count, curves as promised
if(TARGET hyperfit_app AND PYTHON3)
  add_test(NAME study_deterministic
           COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/study_check.py $<TARGET_FILE:hyperfit_app> ${CMAKE_CURRENT_BINARY_DIR})
endif()

# the paper's acceptance figures, checked by an independent program (its own XML parse and FK)
if(TARGET hyperfit_app AND PYTHON3)
  foreach(curve 2d 3d)
    if(curve STREQUAL "2d")
      set(rms 0.35)
    else()
      set(rms 0.65)
    endif()
    add_test(NAME independent_check_paper_${curve}
             COMMAND sh -c "$<TARGET_FILE:hyperfit_app> solve ${PROJECT_SOURCE_DIR}/scenarios/paper_${curve}.yaml --bound 50 > solve_paper_${curve}.json && $<TARGET_FILE:hyperfit_app> solve ${PROJECT_SOURCE_DIR}/scenarios/paper_${curve}.yaml --method single > single_paper_${curve}.json && ${PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/check_solution.py ${PROJECT_SOURCE_DIR}/models/snake24.xml solve_paper_${curve}.json paper_${curve} --rms ${rms} --junctions 1e-6 --single single_paper_${curve}.json"
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  endforeach()
  # 100 random reachable curves (seed 1): every junction met and the shape check passed on at
  # least 99 of them (99 measured), recomputed by an independent program from q, base and the model
  add_test(NAME independent_check_random_curves
           COMMAND sh -c "$<TARGET_FILE:hyperfit_app> study --curves 100 --seed 1 --shape 50 --json study_shape.json > study_shape.txt && ${PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/check_study.py ${PROJECT_SOURCE_DIR}/models/snake24.xml study_shape.json --min 99"
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(independent_check_random_curves PROPERTIES TIMEOUT 900)
endif()
