# A project outside fogmap that uses the installed package, as a user's would.
cmake_minimum_required(VERSION 3.25)
project(fogmap_consumer LANGUAGES CXX)
# No C++ standard set here: fogmap::fogmap carries its own (C++20).
find_package(fogmap CONFIG REQUIRED)
# The data (OCIO config, sample map) where this prefix put it, not where it was configured.
if(NOT EXISTS "${fogmap_DATA_DIR}/ocio/config.ocio")
  message(FATAL_ERROR "fogmap_DATA_DIR is ${fogmap_DATA_DIR}: no ocio/config.ocio there")
endif()
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE fogmap::fogmap)
add_executable(consumer_prt prt.cpp)
target_link_libraries(consumer_prt PRIVATE fogmap::prt)
