# A tiny project that uses an installed hyperfit through find_package: the README's C++ example.
cmake_minimum_required(VERSION 3.16)
project(hyperfit_consumer CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(hyperfit 0.1 REQUIRED COMPONENTS scenario)
add_executable(consumer ${EXAMPLE_SOURCE})
target_link_libraries(consumer hyperfit::hyperfit hyperfit::scenario)
