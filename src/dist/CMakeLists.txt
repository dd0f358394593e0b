# The module controllers in other MPI processes (hyperfit ... --mpi): built when CMake finds an
# MPI with C bindings; without it the app builds as before and --mpi says it is not available.
find_package(MPI COMPONENTS C)
if(MPI_C_FOUND)
  find_package(nlohmann_json REQUIRED)
  add_library(hyperfit_dist STATIC mpi_executor.cc)
  target_link_libraries(hyperfit_dist PUBLIC hyperfit nlohmann_json::nlohmann_json PRIVATE MPI::MPI_C hyperfit_warnings)
  # the C API only: no C++ bindings (Open MPI's mpicxx.h needs libmpi_cxx)
  target_compile_definitions(hyperfit_dist PRIVATE OMPI_SKIP_MPICXX=1 MPICH_SKIP_MPICXX=1)
  message(STATUS "hyperfit: MPI found (${MPI_C_LIBRARIES}): hyperfit --mpi is built")
else()
  message(STATUS "hyperfit: no MPI found: hyperfit --mpi is not built")
endif()
