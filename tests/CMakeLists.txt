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
hyperfit_test(executor_test hyperfit)
hyperfit_test(degenerate_test hyperfit)
hyperfit_test(scenario_test hyperfit hyperfit_io)
hyperfit_test(motion_test hyperfit hyperfit_io)
hyperfit_test(controller_test hyperfit hyperfit_io)
if(TARGET hyperfit_render AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render_test.cc)
  hyperfit_test(render_test hyperfit_render)
endif()
if(TARGET hyperfit_sim AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sim_test.cc)
  hyperfit_test(sim_test hyperfit_sim)
endif()

# the hyperfit binary's gen, solve --keyframe and --version, and the keyframe writer
if(TARGET hyperfit_app)
  hyperfit_test(cli_test hyperfit hyperfit_io)
  add_dependencies(cli_test hyperfit_app)
  target_compile_definitions(cli_test PRIVATE HYPERFIT_APP="$<TARGET_FILE:hyperfit_app>"
                                              HYPERFIT_VERSION="${PROJECT_VERSION}")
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

# `hyperfit compare --plot` writes a PNG overlaying two logs (scripts/plot_log.py)
if(TARGET hyperfit_app AND TARGET hyperfit_sim)
  add_test(NAME cli_compare_plot
           COMMAND sh -c "rm -rf compare_plot.png compare_a compare_b && $<TARGET_FILE:hyperfit_app> run ${PROJECT_SOURCE_DIR}/scenarios/gravity_compensated.yaml --no-render --out compare_a > /dev/null && $<TARGET_FILE:hyperfit_app> run ${PROJECT_SOURCE_DIR}/scenarios/gravity_uncompensated.yaml --no-render --out compare_b > /dev/null && { $<TARGET_FILE:hyperfit_app> compare compare_a/log.csv compare_b/log.csv --plot compare_plot.png > compare_plot.txt; test $? -le 1; } && test -s compare_plot.png && head -c 8 compare_plot.png | grep -q PNG"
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

# scripts/plot_log.py (errors.png, compare --plot) with Debian's Python and matplotlib
find_program(HYPERFIT_TEST_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(HYPERFIT_TEST_PYTHON)
  add_test(NAME plot_log_script
           COMMAND ${HYPERFIT_TEST_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/plot_log_test.py
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endif()
# hyperfit study: deterministic whatever the job count, curves as promised
if(TARGET hyperfit_app AND PYTHON3)
  add_test(NAME study_deterministic
           COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/study_check.py $<TARGET_FILE:hyperfit_app> ${CMAKE_CURRENT_BINARY_DIR})
endif()

# the paper's acceptance figures of the fixed-junction scheme, checked by an independent program
# (its own XML parse and FK)
if(TARGET hyperfit_app AND PYTHON3)
  foreach(curve 2d 3d)
    # the shape RMS the greedy junction planner reached before the survey (commit b110eb2)
    if(curve STREQUAL "2d")
      set(rms 0.0983)
    else()
      set(rms 0.372)
    endif()
    add_test(NAME independent_check_paper_${curve}
             COMMAND sh -c "$<TARGET_FILE:hyperfit_app> solve ${PROJECT_SOURCE_DIR}/scenarios/paper_${curve}.yaml --method modular --bound 50 > solve_paper_${curve}.json && $<TARGET_FILE:hyperfit_app> solve ${PROJECT_SOURCE_DIR}/scenarios/paper_${curve}.yaml --method single > single_paper_${curve}.json && ${PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/check_solution.py ${PROJECT_SOURCE_DIR}/models/snake24.xml solve_paper_${curve}.json paper_${curve} --rms ${rms} --junctions 1e-6 --single single_paper_${curve}.json"
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  endforeach()
  # 100 random reachable curves (seed 1): every junction met and the shape check passed on at
  # least 99 of them (100 measured), recomputed by an independent program from q, base and the
  # model; their median shape RMS at most the greedy planner's before the survey (0.0865, commit
  # b110eb2: 0.0592 measured), and never worse than Eq. 1's junctions where those are all met
  add_test(NAME independent_check_random_curves
           COMMAND sh -c "$<TARGET_FILE:hyperfit_app> study --curves 100 --seed 1 --method modular --shape 50 --json study_shape.json > study_shape.txt && ${PYTHON3} ${PROJECT_SOURCE_DIR}/scripts/check_study.py ${PROJECT_SOURCE_DIR}/models/snake24.xml study_shape.json --min 99 --median-rms 0.0865 --eq1"
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(independent_check_random_curves PROPERTIES TIMEOUT 900)
endif()

if(TARGET hyperfit_app AND HYPERFIT_TEST_PYTHON)
  # the whole-body method on the paper's curves (0.0725 and 0.1382 measured): below the RMS bars,
  # the tip on the curve anywhere along it (on the smooth curve through the samples: within the
  # check's own polyline's 1e-7), the module ends free (link ends like the others), and a local
  # optimum: an independent whole-body polish gains at most 3 % (Debian's Python: numpy, scipy)
  foreach(curve 2d 3d)
    if(curve STREQUAL "2d")
      set(rms 0.078)
    else()
      set(rms 0.165)
    endif()
    add_test(NAME independent_check_wholebody_paper_${curve}
             COMMAND sh -c "$<TARGET_FILE:hyperfit_app> solve ${PROJECT_SOURCE_DIR}/scenarios/paper_${curve}.yaml --method wholebody > wholebody_paper_${curve}.json && ${HYPERFIT_TEST_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/check_solution.py ${PROJECT_SOURCE_DIR}/models/snake24.xml wholebody_paper_${curve}.json paper_${curve} --rms ${rms} --tip-on-curve --free-junctions --optimality 0.03"
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  endforeach()
endif()

# the module controllers in MPI ranks (hyperfit --mpi, tests/mpi/check_mpi.py): the same q and
# targets as the threads, 384 joints on 9 and 49 ranks, a late and a killed rank; skipped (with
# the reason) when the build has no MPI
if(TARGET hyperfit_app AND PYTHON3)
  if(TARGET hyperfit_dist AND MPIEXEC_EXECUTABLE)
    set(_mpi_checks solve moving wholebody late killed study)
    if(HYPERFIT_SANITIZE)
      # Open MPI's own allocations at exit are not ours: LeakSanitizer off for these runs only
      # (AddressSanitizer and UBSan still check every rank)
      set(_mpi_env "ASAN_OPTIONS=detect_leaks=0")
    else()
      set(_mpi_env "HYPERFIT_MPI_TEST=1")
    endif()
    foreach(check IN LISTS _mpi_checks)
      add_test(NAME mpi_${check}
               COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/mpi/check_mpi.py $<TARGET_FILE:hyperfit_app>
                       ${MPIEXEC_EXECUTABLE} ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/mpi ${check})
      set_tests_properties(mpi_${check} PROPERTIES TIMEOUT 300 ENVIRONMENT "${_mpi_env}" LABELS mpi
                                                   RESOURCE_LOCK mpi)
    endforeach()
    # 384 joints (48 modules: longer than an MJCF can nest) on 9 and on 49 ranks, oversubscribed:
    # the cold solve and 3 control ticks give the threads' q bit for bit
    add_executable(mpi_chain_check mpi/mpi_chain_check.cc)
    target_link_libraries(mpi_chain_check PRIVATE hyperfit_dist hyperfit_warnings)
    foreach(ranks 9 49)
      add_test(NAME mpi_384_joints_${ranks}_ranks
               COMMAND ${MPIEXEC_EXECUTABLE} -n ${ranks} --oversubscribe $<TARGET_FILE:mpi_chain_check> 384 3)
      set_tests_properties(mpi_384_joints_${ranks}_ranks PROPERTIES TIMEOUT 300 LABELS mpi RESOURCE_LOCK mpi
                           ENVIRONMENT "${_mpi_env};OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
    endforeach()
    add_test(NAME mpi_without_mpirun
             COMMAND ${PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/mpi/check_mpi.py $<TARGET_FILE:hyperfit_app>
                     ${MPIEXEC_EXECUTABLE} ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/mpi nompi)
    set_tests_properties(mpi_without_mpirun PROPERTIES TIMEOUT 60 ENVIRONMENT "${_mpi_env}" LABELS mpi)
  else()
    add_test(NAME mpi_skipped COMMAND ${CMAKE_COMMAND} -E echo
             "MPI tests skipped: this build has no MPI (apt-get install libopenmpi-dev openmpi-bin, configure again)")
    set_tests_properties(mpi_skipped PROPERTIES LABELS mpi SKIP_REGULAR_EXPRESSION "MPI tests skipped")
  endif()
endif()

# the run gallery (scripts/gallery.py): the committed pages match the summaries, and
# renders/index.html and a scenario's page load every image in headless Chromium (skipped
# without Chromium)
if(HYPERFIT_TEST_PYTHON)
  add_test(NAME gallery_up_to_date COMMAND ${HYPERFIT_TEST_PYTHON} ${PROJECT_SOURCE_DIR}/scripts/gallery.py --check)
  add_test(NAME gallery_in_browser
           COMMAND ${HYPERFIT_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/gallery_check.py
                   ${PROJECT_SOURCE_DIR}/renders ${CMAKE_CURRENT_BINARY_DIR}/gallery serpenoid)
  set_tests_properties(gallery_in_browser PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()

# scripts/check_solution.py's --curve-json, --tip-on-curve and --optimality on synthetic answers,
# with Debian's Python, numpy and scipy
if(HYPERFIT_TEST_PYTHON)
  add_test(NAME check_solution_script
           COMMAND ${HYPERFIT_TEST_PYTHON} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/check_solution_test.py
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endif()

# robot-made curves: the generating configuration on its own curve
hyperfit_test(robot_made_test hyperfit)
# hyperfit study --reachable: deterministic whatever the job count, the generator's curves made
# by their configurations (checked by an independent forward kinematics)
if(TARGET hyperfit_app AND HYPERFIT_TEST_PYTHON)
  add_test(NAME study_reachable
           COMMAND ${HYPERFIT_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/reachable_check.py $<TARGET_FILE:hyperfit_app>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(study_reachable PROPERTIES TIMEOUT 600)
endif()

# the whole-body shape solver: multiple shooting over the modules
hyperfit_test(wholebody_test hyperfit hyperfit_io)
# ... and as the scheme's method `wholebody` (Scheme::Solve, Scheme::Track)
hyperfit_test(wholebody_method_test hyperfit hyperfit_io)

# straight-then-bend windows of an insertion-like path: every whole-body module converges
if(TARGET hyperfit_app AND HYPERFIT_TEST_PYTHON)
  add_test(NAME straight_bend_windows
           COMMAND ${HYPERFIT_TEST_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/straight_bend_check.py $<TARGET_FILE:hyperfit_app>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/straight_bend)
  set_tests_properties(straight_bend_windows PROPERTIES TIMEOUT 300)
endif()
