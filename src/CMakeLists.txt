# hyperfit core: kinematics, curves and the control scheme. No OpenGL here.
add_library(hyperfit
  model/chain.cc
  model/mujoco_util.cc
  model/snake_generator.cc
)
file(GLOB HYPERFIT_CURVE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/curve/*.cc)
file(GLOB_RECURSE HYPERFIT_SCHEME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/scheme/*.cc)
target_sources(hyperfit PRIVATE ${HYPERFIT_CURVE_SOURCES} ${HYPERFIT_SCHEME_SOURCES} control/planner.cc control/base_roll.cc control/controller.cc)
add_library(hyperfit::hyperfit ALIAS hyperfit)
# sanitized code needs the sanitizer runtimes wherever this static library is linked
if(HYPERFIT_SANITIZE)
  target_link_options(hyperfit INTERFACE -fsanitize=address,undefined)
endif()
target_include_directories(hyperfit PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(hyperfit PUBLIC mujoco::mujoco Eigen3::Eigen Threads::Threads
                                PRIVATE $<BUILD_INTERFACE:hyperfit_warnings>)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render/CMakeLists.txt AND HYPERFIT_BUILD_RENDER)
  add_subdirectory(render)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/io/CMakeLists.txt)
  add_subdirectory(io)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/sim/CMakeLists.txt AND HYPERFIT_BUILD_RENDER AND HYPERFIT_BUILD_SIM)
  add_subdirectory(sim)
endif()
option(HYPERFIT_WITH_MPI "Build the MPI executor (hyperfit --mpi) when MPI is found" ON)
if(HYPERFIT_WITH_MPI AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/dist/CMakeLists.txt)
  add_subdirectory(dist)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/app/CMakeLists.txt)
  add_subdirectory(app)
endif()

# install: the core library (hyperfit::hyperfit), the scenario loader (hyperfit::scenario) and
# the simulation with its renderer (hyperfit::sim, hyperfit::render), their headers under
# include/hyperfit/, and a CMake package: find_package(hyperfit COMPONENTS scenario sim).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
set(HYPERFIT_INSTALL_TARGETS hyperfit)
foreach(_t hyperfit_io hyperfit_render hyperfit_sim)
  if(TARGET ${_t})
    list(APPEND HYPERFIT_INSTALL_TARGETS ${_t})
  endif()
endforeach()
install(TARGETS ${HYPERFIT_INSTALL_TARGETS} EXPORT hyperfitTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/hyperfit DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT hyperfitTargets NAMESPACE hyperfit:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hyperfit)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/hyperfitConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/hyperfitConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hyperfit)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/hyperfitConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/hyperfitConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/hyperfitConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hyperfit)
