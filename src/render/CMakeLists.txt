# hyperfit_render: offscreen (OSMesa) rendering of MuJoCo scenes and figures, PNG files, MP4s.
#
# Only OSMesa is linked for GL: MuJoCo's GL loader takes OSMesaGetProcAddress from the
# process's global symbols. Linking libEGL, libGLX, libGL or GLFW here would let it pick
# eglGetProcAddress/glXGetProcAddressARB instead, which do not work with an OSMesa context.
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)

# Debian's liblodepng-dev ships neither a CMake config nor a pkg-config file.
find_path(LODEPNG_INCLUDE_DIR lodepng.h)
find_library(LODEPNG_LIBRARY NAMES lodepng)
if(NOT LODEPNG_INCLUDE_DIR OR NOT LODEPNG_LIBRARY)
  message(FATAL_ERROR "lodepng not found (Debian: apt-get install liblodepng-dev)")
endif()
if(NOT TARGET hyperfit_lodepng)
  add_library(hyperfit_lodepng UNKNOWN IMPORTED)
  set_target_properties(hyperfit_lodepng PROPERTIES
    IMPORTED_LOCATION "${LODEPNG_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${LODEPNG_INCLUDE_DIR}")
endif()

add_library(hyperfit_render
  gl_context.cc
  image.cc
  renderer.cc
  video.cc
)
add_library(hyperfit::render ALIAS hyperfit_render)
set_target_properties(hyperfit_render PROPERTIES EXPORT_NAME render)
target_link_libraries(hyperfit_render
  PUBLIC hyperfit
  PRIVATE $<BUILD_INTERFACE:hyperfit_warnings> PkgConfig::OSMESA hyperfit_lodepng)
# Code compiled with sanitizers needs their runtimes wherever this static library is linked;
# PRIVATE hyperfit_warnings does not carry its link options to consumers.
if(HYPERFIT_SANITIZE)
  target_link_options(hyperfit_render INTERFACE -fsanitize=address,undefined)
endif()
