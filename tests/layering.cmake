# Each layer compiles against its own include root (build/layers/<layer>):
# an include of a layer below it compiles, one of a layer above it must not.
# -DCXX=<compiler> -DLAYERS=<build>/layers -DGENERATED=<build>/generated -DWORK=<scratch>
file(MAKE_DIRECTORY ${WORK})
function(expect_compile layer header should)
  file(WRITE ${WORK}/${layer}.cpp "#include \"${header}\"\n")
  execute_process(COMMAND ${CXX} -std=c++20 -fsyntax-only -I${LAYERS}/${layer} -I${GENERATED} ${WORK}/${layer}.cpp
                  RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(should AND NOT rc EQUAL 0)
    message(FATAL_ERROR "${layer} cannot include ${header}, a layer it may use:\n${err}")
  elseif(NOT should AND rc EQUAL 0)
    message(FATAL_ERROR "${layer} includes ${header}, a layer above it, and compiles")
  endif()
endfunction()
expect_compile(core core/kernel.h TRUE)
expect_compile(core pipeline/convolve.h FALSE)  # the wrong way: core -> pipeline
expect_compile(core sh/sh_transform.h FALSE)
expect_compile(sh io/image_io.h FALSE)
expect_compile(io sh/sh_transform.h FALSE)
expect_compile(pixel sh/sh_transform.h TRUE)
expect_compile(pixel io/image_io.h FALSE)       # pixel-space numerics do no I/O
expect_compile(pixel pipeline/convolve.h FALSE)
expect_compile(pipeline pixel/split.h TRUE)
expect_compile(engine pixel/split.h TRUE)
expect_compile(engine io/image_io.h FALSE)       # the engine layer makes bytes, the pipeline writes files
expect_compile(pipeline engine/cube.h TRUE)
expect_compile(pixel engine/cube.h FALSE)
expect_compile(pipeline prt/transfer.h FALSE)
expect_compile(prt pipeline/convolve.h FALSE)
