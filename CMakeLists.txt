cmake_minimum_required(VERSION 3.25)
project(fogmap VERSION 0.1.0 LANGUAGES CXX
        DESCRIPTION "Analytic single-scattering fog for image-based lighting")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(FOGMAP_BUILD_TESTS "Build the test suite" ON)

include(GNUInstallDirs)
find_package(PkgConfig REQUIRED)

add_library(fogmap_warnings INTERFACE)
target_compile_options(fogmap_warnings INTERFACE -Wall -Wextra -Wpedantic)
# GCC 12 reports a false -Wrestrict inside libstdc++ for "literal" + std::string
# (GCC bug 105329); it is fixed in GCC 13.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(fogmap_warnings INTERFACE -Wno-restrict)
endif()

configure_file(src/version.h.in ${CMAKE_BINARY_DIR}/generated/fogmap_version.h @ONLY)

# --- the numerical core: no I/O --------------------------------------------
add_library(fogmap_core STATIC
  src/core/quadrature.cpp
  src/core/special_f.cpp
  src/core/airlight.cpp
  src/core/psf.cpp
  src/core/zonal.cpp
  src/core/surface.cpp
  src/core/kernel.cpp
  src/core/latlong.cpp
  src/core/direct.cpp
  src/core/parallel.cpp)
target_include_directories(fogmap_core PUBLIC src ${CMAKE_BINARY_DIR}/generated)
find_package(Threads REQUIRED)
target_link_libraries(fogmap_core PUBLIC Threads::Threads PRIVATE fogmap_warnings)

# --- spherical harmonics, image I/O and the convolve pipeline --------------
# pkg-config rather than OpenImageIOConfig.cmake: Debian 12's config names
# /usr/include/opencv4 as an include path even when OpenCV is not installed.
pkg_check_modules(OIIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(OpenMP REQUIRED)
pkg_check_modules(SHARP REQUIRED IMPORTED_TARGET libsharp)
pkg_check_modules(OCIO REQUIRED IMPORTED_TARGET OpenColorIO)
find_package(OpenEXR REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_library(fogmap_pipeline STATIC
  src/sh/sh_transform.cpp
  src/io/image_io.cpp
  src/pipeline/latlong_sh.cpp
  src/pipeline/split.cpp
  src/pipeline/convolve.cpp
  src/pipeline/bench.cpp
  src/pipeline/bench_convolve.cpp)
target_link_libraries(fogmap_pipeline PUBLIC fogmap_core
  PRIVATE PkgConfig::OIIO OpenEXR::OpenEXR PkgConfig::SHARP PkgConfig::OCIO OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json fogmap_warnings)
target_compile_definitions(fogmap_pipeline PRIVATE FOGMAP_SOURCE_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

# --- the fogmap executable ---------------------------------------------------
add_executable(fogmap cli/fogmap_main.cpp cli/args.cpp cli/cmd_kernel.cpp cli/cmd_convolve.cpp cli/cmd_bench.cpp)
target_link_libraries(fogmap PRIVATE fogmap_pipeline fogmap_warnings)
install(DIRECTORY data/ocio DESTINATION ${CMAKE_INSTALL_DATADIR}/fogmap)
install(TARGETS fogmap RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES man/fogmap.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)

# --- fogview: the OpenGL viewer ----------------------------------------------
option(FOGMAP_BUILD_VIEWER "Build fogview (GLFW, libepoxy, Dear ImGui, GLM)" ON)
if(FOGMAP_BUILD_VIEWER)
  pkg_check_modules(GLFW REQUIRED IMPORTED_TARGET glfw3)
  pkg_check_modules(EPOXY REQUIRED IMPORTED_TARGET epoxy)
  pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)
  find_package(glm REQUIRED)
  add_executable(fogview cli/fogview/main.cpp cli/fogview/environment.cpp cli/fogview/display_transform.cpp cli/args.cpp)
  target_include_directories(fogview PRIVATE /usr/include/imgui/backends)
  target_link_libraries(fogview PRIVATE fogmap_pipeline PkgConfig::OIIO PkgConfig::OCIO PkgConfig::GLFW PkgConfig::EPOXY PkgConfig::IMGUI glm::glm ${CMAKE_DL_LIBS} fogmap_warnings)
  install(TARGETS fogview RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(FILES man/fogview.1 DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
endif()

if(FOGMAP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
