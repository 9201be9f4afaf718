# ibl.ktx2 read by an independent reader, ktx-parse (tests/js, installed by
# scripts/install-deps.sh): the container's format, faces, levels, data
# format descriptor and key/values, and every texel of the RGBA16F file
# equal to the RGBA32F file's rounded to half; dfg.ktx2 likewise (2D, RG).
foreach(format rgba16f rgba32f)
  file(REMOVE_RECURSE ${WORK}/${format})
  execute_process(COMMAND ${FOGMAP} convolve ${MAP} -o ${WORK}/${format} --tsv 0.5 --outputs ibl,dfg --dfg-size 32 --cube-size 16 --cube-min-size 4 --ktx-format ${format} -q
    RESULT_VARIABLE rc ERROR_VARIABLE err)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "fogmap convolve --ktx-format ${format} failed (${rc}): ${err}")
  endif()
endforeach()
if(NOT EXISTS ${JS}/node_modules/ktx-parse/package.json)
  message(FATAL_ERROR "ktx-parse is not installed in ${JS}: run scripts/install-deps.sh")
endif()
# Filament's mapping at 3 levels: r = 1 - sqrt(1 - i/2).
execute_process(COMMAND ${NODE} ${JS}/read_ktx2.mjs ${WORK}/rgba16f/ibl.ktx2 ${WORK}/rgba32f/ibl.ktx2 3 0 0.2928932188134524 1
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "ktx-parse does not read ibl.ktx2 as written")
endif()
execute_process(COMMAND ${NODE} ${JS}/read_dfg_ktx2.mjs ${WORK}/rgba16f/dfg.ktx2 ${WORK}/rgba32f/dfg.ktx2 32
  RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
message(STATUS "${out}${err}")
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "ktx-parse does not read dfg.ktx2 as written")
endif()
