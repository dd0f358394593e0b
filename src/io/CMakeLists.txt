# scenario files and reports (YAML in, JSON/CSV out); no OpenGL
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
add_library(hyperfit_io scenario.cc report.cc)
target_link_libraries(hyperfit_io PUBLIC hyperfit nlohmann_json::nlohmann_json PRIVATE yaml-cpp hyperfit_warnings)
