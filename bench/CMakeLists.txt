# hyperfit_bench: Google Benchmark suite of the paper's computational-load claims,
# run by scripts/bench.sh, which writes docs/performance.md from its JSON output.
find_package(benchmark REQUIRED)
find_package(orocos_kdl REQUIRED)  # Debian liborocos-kdl-dev: the weighted least-norm peer

add_executable(hyperfit_bench
  bench_main.cc
  common.cc
  alloc_count.cc
  bench_scheme.cc
  bench_wln_kdl.cc
  bench_misc.cc
  bench_track.cc
)
target_include_directories(hyperfit_bench PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_link_libraries(hyperfit_bench PRIVATE hyperfit hyperfit_io ${orocos_kdl_LIBRARIES}
                                             benchmark::benchmark hyperfit_warnings)
target_compile_definitions(hyperfit_bench PRIVATE HYPERFIT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# MuJoCo runner and off-screen frames: only when the simulation (and render) libraries are built
if(TARGET hyperfit_sim)
  target_link_libraries(hyperfit_bench PRIVATE hyperfit_sim)
  target_compile_definitions(hyperfit_bench PRIVATE HYPERFIT_BENCH_HAVE_SIM=1)
endif()
if(TARGET hyperfit_render)
  target_link_libraries(hyperfit_bench PRIVATE hyperfit_render)
  target_compile_definitions(hyperfit_bench PRIVATE HYPERFIT_BENCH_HAVE_RENDER=1)
endif()
if(HYPERFIT_SANITIZE)
  # the sanitizers interpose malloc and operator new themselves
  target_compile_definitions(hyperfit_bench PRIVATE HYPERFIT_BENCH_NO_ALLOC_COUNT=1)
endif()
set_target_properties(hyperfit_bench PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# smoke test: the binary runs one cheap case (never asserts on time)
if(HYPERFIT_BUILD_TESTS)
  add_test(NAME bench_smoke COMMAND hyperfit_bench --benchmark_filter=^fit/prune/k:1/step:100$
                                    --benchmark_min_time=0.001)
endif()
