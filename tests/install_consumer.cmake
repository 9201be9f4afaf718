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

file(REMOVE_RECURSE ${PREFIX} ${WORK})
run(${CMAKE_COMMAND} --install ${BUILD} --prefix ${PREFIX})
foreach(f include/fogmap/fogmap.h lib/cmake/fogmap/fogmapConfig.cmake lib/pkgconfig/fogmap.pc share/fogmap/city.exr share/fogmap/ocio/config.ocio share/man/man1/fogmap.1 bin/fogmap)
  if(NOT EXISTS ${PREFIX}/${f})
    message(FATAL_ERROR "not installed: ${PREFIX}/${f}")
  endif()
endforeach()

run(${CMAKE_COMMAND} -S ${SOURCE} -B ${WORK}/cmake -G ${GENERATOR} -DCMAKE_CXX_COMPILER=${CXX} -DCMAKE_PREFIX_PATH=${PREFIX})
run(${CMAKE_COMMAND} --build ${WORK}/cmake)
run(${WORK}/cmake/consumer)

set(ENV{PKG_CONFIG_PATH} ${PREFIX}/lib/pkgconfig)
# As a user links: no --static, no -std (the .pc file gives both what is needed).
execute_process(COMMAND pkg-config --cflags --libs fogmap OUTPUT_VARIABLE flags RESULT_VARIABLE rc OUTPUT_STRIP_TRAILING_WHITESPACE)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "pkg-config fogmap failed")
endif()
separate_arguments(flags UNIX_COMMAND "${flags}")
file(WRITE ${WORK}/pc.cpp "#include <fogmap/fogmap.h>\nint main() { return fogmap::make_kernel(\"cosine\").multipliers(2)[0] > 3.14 ? 0 : 1; }\n")
run(${CXX} ${WORK}/pc.cpp -o ${WORK}/pc ${flags})
run(${WORK}/pc)
