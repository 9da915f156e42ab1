# A project outside probe's tree that uses the installed package, as a user's would.
cmake_minimum_required(VERSION 3.25)
project(probe_consumer LANGUAGES CXX)
find_package(probe 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE probe::probe)
