# scenario files and reports (YAML in, JSON/CSV out); no OpenGL
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
add_library(hyperfit_io scenario.cc report.cc keyframe.cc)
add_library(hyperfit::scenario ALIAS hyperfit_io)
set_target_properties(hyperfit_io PROPERTIES EXPORT_NAME scenario)
target_link_libraries(hyperfit_io PUBLIC hyperfit nlohmann_json::nlohmann_json PRIVATE yaml-cpp $<BUILD_INTERFACE:hyperfit_warnings>)
