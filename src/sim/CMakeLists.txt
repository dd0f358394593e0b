# hyperfit_sim: MuJoCo simulation of a solved scheme, tracking logs, summaries, renders and
# the comparison of two runs.
add_library(hyperfit_sim
  simulation.cc
  control_loop.cc
  run.cc
  compare.cc
)
add_library(hyperfit::sim ALIAS hyperfit_sim)
set_target_properties(hyperfit_sim PROPERTIES EXPORT_NAME sim)
target_link_libraries(hyperfit_sim PUBLIC hyperfit hyperfit_io PRIVATE $<BUILD_INTERFACE:hyperfit_warnings>)
if(TARGET hyperfit_render)
  target_link_libraries(hyperfit_sim PUBLIC hyperfit_render)
  target_compile_definitions(hyperfit_sim PUBLIC HYPERFIT_SIM_HAVE_RENDER=1)
endif()
if(HYPERFIT_SANITIZE)
  target_link_options(hyperfit_sim INTERFACE -fsanitize=address,undefined)
endif()
