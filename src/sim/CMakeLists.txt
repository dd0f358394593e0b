# hyperfit_sim: MuJoCo simulation of a solved scheme, tracking logs, summaries, renders and
# the comparison of two runs.
add_library(hyperfit_sim
  robot_state.cc
  simulation.cc
  control_loop.cc
  run.cc
  still.cc
  compare.cc
  plot_script.cc
)
add_library(hyperfit::sim ALIAS hyperfit_sim)
set_target_properties(hyperfit_sim PROPERTIES EXPORT_NAME sim)
target_link_libraries(hyperfit_sim PUBLIC hyperfit hyperfit_io PRIVATE $<BUILD_INTERFACE:hyperfit_warnings>)
# errors.png and compare --plot run scripts/plot_log.py with a Python 3 that has matplotlib:
# Debian's /usr/bin/python3 (python3-matplotlib) before any other python3 on PATH
find_program(HYPERFIT_PLOT_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(NOT HYPERFIT_PLOT_PYTHON)
  set(HYPERFIT_PLOT_PYTHON python3)
endif()
set_property(SOURCE plot_script.cc APPEND PROPERTY COMPILE_DEFINITIONS
  HYPERFIT_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts" HYPERFIT_PYTHON3="${HYPERFIT_PLOT_PYTHON}")
if(TARGET hyperfit_render)
  target_link_libraries(hyperfit_sim PUBLIC hyperfit_render)
  target_compile_definitions(hyperfit_sim PUBLIC HYPERFIT_SIM_HAVE_RENDER=1)
endif()
if(HYPERFIT_SANITIZE)
  target_link_options(hyperfit_sim INTERFACE -fsanitize=address,undefined)
endif()
