# A project outside fogmap that uses the installed package, as a user's would.
cmake_minimum_required(VERSION 3.25)
project(fogmap_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(fogmap CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE fogmap::fogmap)
