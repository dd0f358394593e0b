# A tiny project that uses an installed hyperfit through find_package.
cmake_minimum_required(VERSION 3.16)
project(hyperfit_consumer CXX)
find_package(hyperfit REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer hyperfit::hyperfit)
