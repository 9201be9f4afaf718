# cmake --install into a fresh prefix, then build and run tests/consumer (a
# project outside fogmap: find_package(fogmap CONFIG), fogmap::fogmap) and a
# one-file program through pkg-config against it.
# -DBUILD=<fogmap build> -DPREFIX=<install prefix> -DWORK=<scratch> -DSOURCE=<tests/consumer> -DGENERATOR=... -DCXX=...
function(run)
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "failed (${rc}): ${ARGN}\n${out}\n${err}")
  endif()
  message(STATUS "${out}")
endfunction()

# Installed in one place, then moved: nothing may hold the first prefix.
file(REMOVE_RECURSE ${PREFIX} ${PREFIX}-as-installed ${WORK})
run(${CMAKE_COMMAND} --install ${BUILD} --prefix ${PREFIX}-as-installed)
file(RENAME ${PREFIX}-as-installed ${PREFIX})
foreach(f include/fogmap/fogmap.h include/fogmap/prt/transfer.h lib/pkgconfig/fogmap-prt.pc lib/cmake/fogmap/fogmapConfig.cmake lib/pkgconfig/fogmap.pc share/fogmap/city.exr share/fogmap/ocio/config.ocio share/man/man1/fogmap.1 bin/fogmap)
  if(NOT EXISTS ${PREFIX}/${f})
    message(FATAL_ERROR "not installed: ${PREFIX}/${f}")
  endif()
endforeach()

run(${CMAKE_COMMAND} -S ${SOURCE} -B ${WORK}/cmake -G ${GENERATOR} -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_PREFIX_PATH=${PREFIX})
run(${CMAKE_COMMAND} --build ${WORK}/cmake)
run(${WORK}/cmake/consumer ${WORK}/out-cmake)
run(${WORK}/cmake/consumer_prt)

set(ENV{PKG_CONFIG_PATH} ${PREFIX}/lib/pkgconfig)
# As a user links: no --static, no -std (the .pc file gives both what is needed).
execute_process(COMMAND pkg-config --cflags --libs fogmap OUTPUT_VARIABLE flags RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "pkg-config fogmap failed")
endif()
separate_arguments(flags UNIX_COMMAND "${flags}")
run(${CXX} ${SOURCE}/main.cpp -o ${WORK}/pc ${flags})
run(${WORK}/pc ${WORK}/out-pkg-config)
execute_process(COMMAND pkg-config --cflags --libs fogmap-prt OUTPUT_VARIABLE flags RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "pkg-config fogmap-prt failed")
endif()
separate_arguments(flags UNIX_COMMAND "${flags}")
run(${CXX} ${SOURCE}/prt.cpp -o ${WORK}/pc_prt ${flags})
run(${WORK}/pc_prt)
