# gen_city: seeded generator of city-scale synthetic BA problems in the BAL
# format (see README.md in this folder).
add_executable(gen_city ${PROJECT_SOURCE_DIR}/data/gen_city.c)
target_link_libraries(gen_city m)

# gen_synthetic: the bundled small scene (synth-*.txt), in the demo's
# formats, with the demo's readers, writers and quaternion helpers.
add_executable(gen_synthetic ${PROJECT_SOURCE_DIR}/data/gen_synthetic.c
  ${PROJECT_SOURCE_DIR}/models/euc_io.c ${PROJECT_SOURCE_DIR}/models/text_file.c
  ${PROJECT_SOURCE_DIR}/models/euc_camera.c)
target_include_directories(gen_synthetic PRIVATE ${PROJECT_SOURCE_DIR}/models ${PROJECT_SOURCE_DIR}/include
                                                 ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(gen_synthetic m)

# gen_city_small: a toy problem, then a check that the body matches the
# header "ncams npoints nobs": nobs lines "cam point x y" with indices in
# range, then exactly 9 ncams + 3 npoints single numbers, and nobs >= 2
# npoints (every point seen at least twice).
if(SBA_BUILD_TESTS)
  enable_testing()
  add_test(NAME gen_city_small
    COMMAND sh -c [=[
"$1" 20 2000 --out "$2" || exit 1
awk 'NR == 1 { c = $1; p = $2; o = $3; if (NF != 3) bad++; next }
     NR <= o + 1 { if (NF != 4 || $1 < 0 || $1 >= c || $2 < 0 || $2 >= p) bad++; next }
     { if (NF != 1) bad++; n++ }
     END { if (bad || NR < o + 1 || n != 9 * c + 3 * p || o < 2 * p) {
             printf "BAL counts mismatch: header %d %d %d, %d bad lines, %d parameters\n", c, p, o, bad, n
             exit 1 }
           printf "ok: %d cameras, %d points, %d observations\n", c, p, o }' "$2"
]=] sh $<TARGET_FILE:gen_city> ${CMAKE_CURRENT_BINARY_DIR}/city-20.txt)
  # the committed synth-*.txt are what the generator writes
  add_test(NAME gen_synthetic_reproducible
    COMMAND sh -c [=[
"$1" "$2/synth" > /dev/null || exit 1
for f in cams pts calib true-cams true-pts; do
  cmp "$2/synth-$f.txt" "$3/synth-$f.txt" || exit 1
done
echo "ok: synth-*.txt reproduced byte for byte"
]=] sh $<TARGET_FILE:gen_synthetic> ${CMAKE_CURRENT_BINARY_DIR}
       ${PROJECT_SOURCE_DIR}/data)
endif()

# permute_bal: a BAL problem with its cameras renumbered at random (seeded),
# for benchmarks of camera orderings (tests/bench/permuted.sh); the demo's
# BAL reader and writer.
add_executable(permute_bal ${PROJECT_SOURCE_DIR}/data/permute_bal.c
  ${PROJECT_SOURCE_DIR}/models/bal_io.c ${PROJECT_SOURCE_DIR}/models/text_file.c)
target_include_directories(permute_bal PRIVATE ${PROJECT_SOURCE_DIR}/models
                                               ${PROJECT_SOURCE_DIR}/include)
target_link_libraries(permute_bal m)
