# Messages and exit codes for mistakes a user makes, through the real
# executables (no display needed: fogview checks its options first).
# -DFOGMAP=... -DVIEWER=... (optional) -DWORK=<scratch folder>
include(${CMAKE_CURRENT_LIST_DIR}/run_expect.cmake)

file(REMOVE_RECURSE ${WORK})
file(MAKE_DIRECTORY ${WORK})
file(WRITE ${WORK}/a-file "not a folder")
set(map ${WORK}/missing.exr)

run_expect(2 "-o/--output: the folder name is empty" ${FOGMAP} convolve ${map} --output= --tsv 1)
run_expect(2 "--tsv needs a value \\(T\\), got the option -o" ${FOGMAP} convolve ${map} --tsv -o out)
run_expect(2 "--phong: specular_s0001 is asked for twice" ${FOGMAP} convolve ${map} -o ${WORK}/o --tsv 1 --phong 1,1)
# The engine outputs' options, named as flags; a cube far finer than the input is refused before any work.
run_expect(2 "--cube-size must be a power of two" ${FOGMAP} convolve ${map} -o ${WORK}/o --tsv 1 --engine --cube-size 300)
run_expect(2 "--roughness-mapping: expected filament or linear, got 'cubic'" ${FOGMAP} convolve ${map} -o ${WORK}/o --tsv 1 --engine --roughness-mapping cubic)
run_expect(2 "--ktx-format: expected rgba16f or rgba32f" ${FOGMAP} convolve ${map} -o ${WORK}/o --tsv 1 --engine --ktx-format bc6h)
run_expect(2 "--outputs: the ibl cubes are made by the split method only" ${FOGMAP} convolve ${map} -o ${WORK}/o --tsv 1 --engine --method sh)
run_expect(2 "--cube-size 4096 is more than 4 times what" ${FOGMAP} convolve ${MAP} -o ${WORK}/engine-too-fine --tsv 1 --engine --cube-size 4096)
if(EXISTS ${WORK}/engine-too-fine)
  message(FATAL_ERROR "a refused --cube-size left ${WORK}/engine-too-fine behind")
endif()
# The medium's phase and albedo: named flags, and the isotropic-only outputs refuse them.
run_expect(2 "--phase: g must be a number in \\(-1, 1\\), got '1'" ${FOGMAP} convolve ${map} -o ${WORK}/o --tsv 1 --phase hg:g=1)
run_expect(2 "--phase: expected isotropic or hg:g=G, got 'mie'" ${FOGMAP} convolve ${map} -o ${WORK}/o --tsv 1 --phase mie)
run_expect(2 "--albedo must lie in \\[0, 1\\]" ${FOGMAP} convolve ${map} -o ${WORK}/o --tsv 1 --albedo 2)
run_expect(2 "--scattering: expected single, all or auto, got 'double'" ${FOGMAP} convolve ${map} -o ${WORK}/o --tsv 1 --scattering double)
run_expect(2 "outputs: runtime holds single scattering only" ${FOGMAP} convolve ${map} -o ${WORK}/o --tsv 1 --scattering all --outputs runtime)
run_expect(2 "--scattering: all orders at Tsv 800 \\(g 0, albedo 1\\) take walks of about 320800 collisions, beyond the 2000" ${FOGMAP} convolve ${map} -o ${WORK}/o --tsv 800 --scattering all)
run_expect(2 "--outputs: basis is the paper's factorisation \\(eq. 22\\), isotropic" ${FOGMAP} convolve ${map} -o ${WORK}/o --tsv 1 --phase hg:g=0.85 --outputs basis)
run_expect(2 "--outputs: runtime is built for albedo 1" ${FOGMAP} convolve ${map} -o ${WORK}/o --tsv 1 --albedo 0.8 --outputs runtime)
run_expect(2 "--psf: the factorisation npsf is the paper's isotropic medium" ${FOGMAP} convolve ${map} -o ${WORK}/o --tsv 1 --albedo 0.8 --psf npsf)
run_expect(2 "--beta times --distance overflows" ${FOGMAP} convolve ${map} -o ${WORK}/o --beta 1e200 --distance 1e200)
run_expect(2 "--tsv is given twice" ${FOGMAP} convolve ${map} -o ${WORK}/o --tsv 1 --tsv 2)
run_expect(2 "--point and --accuracy are different reports" ${FOGMAP} kernel --point --accuracy)
# The bench checks its output folder before measuring anything.
run_expect(5 "a-file: cannot create the output folder" ${FOGMAP} bench --quick -o ${WORK}/a-file)
# A bad $OCIO is named as the variable, not as --ocio-config.
run_expect(2 "\\$OCIO /nonexistent/config.ocio" ${CMAKE_COMMAND} -E env OCIO=/nonexistent/config.ocio ${FOGMAP} convolve ${MAP} -o ${WORK}/o --tsv 1)
# Long kernel work shows its progress on a terminal (script gives it one).
find_program(SCRIPT script)
if(SCRIPT)
  run_expect(0 "multipliers 100%" ${SCRIPT} -qec "${FOGMAP} kernel --tsv 1 --lmax 4096 > /dev/null" /dev/null)
endif()
if(VIEWER)
  run_expect(2 "--size: expected WxH, got '320x180junk'" ${VIEWER} --mode points --size 320x180junk)
  run_expect(2 "--phase: expected isotropic or hg:g=G, got 'rayleigh'" ${VIEWER} ${map} --phase rayleigh)
  run_expect(2 "--scattering: expected single or all, got 'many'" ${VIEWER} ${map} --scattering many)
  run_expect(2 "--scattering: an output folder.s maps hold their scattering already" ${VIEWER} ${WORK} --scattering all)
  run_expect(2 "--lights: expected X,Y,Z,I;... finite" ${VIEWER} --mode points --lights 0,2,2,inf)
  run_expect(2 "--mode engine needs a fogmap output folder with ibl.ktx2" ${VIEWER} --mode engine ${map})
  run_expect(2 "--roughness is for --mode engine" ${VIEWER} --mode points --roughness 0.5)
  run_expect(2 "--roughness must lie in \\[0, 1\\]" ${VIEWER} --mode engine ${WORK} --roughness 2)
  file(MAKE_DIRECTORY ${WORK}/no-engine)
  run_expect(3 "no-engine/ibl.ktx2: no such file \\(made by fogmap convolve MAP -o DIR --outputs ibl or --engine\\)" ${VIEWER} --mode engine ${WORK}/no-engine)
endif()
file(REMOVE_RECURSE ${WORK})

# The programs' OpenMP threads sleep between regions unless the user says
# otherwise (cli/wait_policy.cpp): libgomp's own report of its settings.
set(no_policy ${CMAKE_COMMAND} -E env --unset=OMP_WAIT_POLICY --unset=GOMP_SPINCOUNT OMP_DISPLAY_ENV=verbose)
run_expect(0 "GOMP_SPINCOUNT = '0'" ${no_policy} ${FOGMAP} kernel --list)
run_expect(0 "OMP_WAIT_POLICY = 'ACTIVE'.*GOMP_SPINCOUNT = '30000000000'" ${no_policy} OMP_WAIT_POLICY=active ${FOGMAP} kernel --list)
run_expect(0 "GOMP_SPINCOUNT = '1000'" ${no_policy} GOMP_SPINCOUNT=1000 ${FOGMAP} kernel --list)
if(VIEWER)
  run_expect(0 "GOMP_SPINCOUNT = '0'" ${no_policy} ${VIEWER} --help)
endif()
