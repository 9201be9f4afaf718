find_package(GTest REQUIRED)

add_executable(fogmap_tests
  test_quadrature.cpp
  test_special_f.cpp
  test_airlight.cpp
  test_psf_zonal.cpp
  test_surface.cpp)
target_link_libraries(fogmap_tests PRIVATE fogmap_core fogmap_warnings GTest::gtest GTest::gtest_main)
include(GoogleTest)
gtest_discover_tests(fogmap_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# The CLI is tested through the installed interface: the real executable.
add_test(NAME cli.kernel COMMAND ${CMAKE_COMMAND}
  -DFOGMAP=$<TARGET_FILE:fogmap> -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_kernel.cmake)

add_executable(fogmap_pipeline_tests test_convolve.cpp)
target_link_libraries(fogmap_pipeline_tests PRIVATE fogmap_pipeline fogmap_warnings GTest::gtest GTest::gtest_main PkgConfig::OIIO)
target_compile_definitions(fogmap_pipeline_tests PRIVATE
  FOGMAP_EXE="$<TARGET_FILE:fogmap>"
  FOGMAP_SHARED_HDRI="${PROJECT_SOURCE_DIR}/data")
add_dependencies(fogmap_pipeline_tests fogmap)
gtest_discover_tests(fogmap_pipeline_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)

# Every option that --help lists is documented in the man page.
add_test(NAME docs.man_page_lists_every_option COMMAND ${CMAKE_COMMAND}
  -DFOGMAP=$<TARGET_FILE:fogmap> -DMAN=${PROJECT_SOURCE_DIR}/man/fogmap.1 -P ${CMAKE_CURRENT_SOURCE_DIR}/man_page.cmake)
