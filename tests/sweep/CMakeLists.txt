# Tests of scripts/sweep (bash, jq, GNU parallel, Slurm): each script gets the highway binary
# and a scratch folder. They run once, on the release build (label no-sanitize).
foreach(name plan bad_grids run resume only import model merge slurm make_model)
  add_test(NAME "sweep: ${name}"
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/${name}.sh $<TARGET_FILE:highway>
                   ${CMAKE_CURRENT_BINARY_DIR}/${name})
  set_tests_properties("sweep: ${name}" PROPERTIES LABELS "sweep;no-sanitize" TIMEOUT 180
                       SKIP_RETURN_CODE 77)
endforeach()
set_tests_properties("sweep: slurm" PROPERTIES LABELS "sweep;slurm;no-sanitize")
