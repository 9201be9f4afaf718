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
