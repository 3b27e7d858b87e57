include(GoogleTest)

# The instruction sets this machine's processor reports, read at configure
# time from /proc/cpuinfo (independently of the kernels' own check): the
# lanes test fails if one of them did not run.
set(PFMC_EXPECT_ISAS generic)
if(EXISTS /proc/cpuinfo)
  file(READ /proc/cpuinfo PFMC_CPUINFO)
  if(PFMC_CPUINFO MATCHES "[ \t]avx2[ \n]")
    string(APPEND PFMC_EXPECT_ISAS ",avx2")
  endif()
  if(PFMC_CPUINFO MATCHES "[ \t]avx512f[ \n]" AND PFMC_CPUINFO MATCHES "[ \t]avx512dq[ \n]"
     AND PFMC_CPUINFO MATCHES "[ \t]avx512vl[ \n]" AND PFMC_CPUINFO MATCHES "[ \t]avx512bw[ \n]")
    string(APPEND PFMC_EXPECT_ISAS ",avx512")
  endif()
endif()
message(STATUS "pfmc: instruction sets the lanes test expects: ${PFMC_EXPECT_ISAS}")

# pfmc_test(name [LABELS l1 l2]) builds tests/name.cpp against every layer and
# registers each TEST with CTest. Tests run from the source tree so that they
# can read configs/ by relative path.
function(pfmc_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "LABELS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE pfmc::analysis GTest::gtest_main pfmc_warnings)
  target_compile_definitions(${name} PRIVATE PFMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}" PFMC_BINARY="$<TARGET_FILE:pfmc>")
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 600)
  endif()
  gtest_discover_tests(${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
    PROPERTIES LABELS "${T_LABELS}" TIMEOUT ${T_TIMEOUT} ENVIRONMENT "PFMC_EXPECT_ISAS=${PFMC_EXPECT_ISAS}"
    DISCOVERY_TIMEOUT 60)
endfunction()

pfmc_test(test_terrain LABELS unit)
pfmc_test(test_svv LABELS unit)
pfmc_test(test_obstacles LABELS unit)
pfmc_test(test_route LABELS unit)
pfmc_test(test_gust_field LABELS unit)
pfmc_test(test_wind_estimate LABELS unit)
pfmc_test(test_formation LABELS unit)
pfmc_test(test_vehicle LABELS unit)
pfmc_test(test_wind LABELS unit)
pfmc_test(test_random LABELS unit)
pfmc_test(test_fastmath LABELS unit)
pfmc_test(test_lanes LABELS unit)
pfmc_test(test_energy LABELS unit)
pfmc_test(test_step LABELS unit)
pfmc_test(test_single_parafoil LABELS behaviour)
pfmc_test(test_paper_scenario LABELS behaviour)
pfmc_test(test_large_formation LABELS behaviour)
pfmc_test(test_cli LABELS cli)
pfmc_test(test_bad_input LABELS cli)
add_dependencies(test_cli pfmc)
pfmc_test(test_allocation LABELS unit)
pfmc_test(test_campaign LABELS campaign)
pfmc_test(test_reproduce LABELS campaign)
pfmc_test(test_interrupt LABELS campaign)
pfmc_test(test_shards LABELS campaign)
add_dependencies(test_shards pfmc)
if(PFMC_MPI)
  pfmc_test(test_mpi LABELS mpi)
  add_dependencies(test_mpi pfmc)
endif()
# The golden runs once more under each narrower instruction set of the step
# loop's lanes (where the processor runs it, else under the widest it does).
foreach(isa generic avx2)
  gtest_discover_tests(test_reproduce WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} TEST_PREFIX "${isa}."
    PROPERTIES LABELS campaign ENVIRONMENT PFMC_SIMD=${isa} TIMEOUT 600 DISCOVERY_TIMEOUT 60)
endforeach()
add_dependencies(test_campaign pfmc)
pfmc_test(test_families LABELS campaign)
add_dependencies(test_families pfmc)
pfmc_test(test_stats LABELS unit)
pfmc_test(test_effects LABELS unit)
pfmc_test(test_coverage LABELS statistics)
pfmc_test(test_sensitivity LABELS unit)
pfmc_test(test_library LABELS behaviour)
pfmc_test(test_compare LABELS statistics)
add_dependencies(test_compare pfmc)
pfmc_test(test_record_fields LABELS campaign)
pfmc_test(test_sweep_report LABELS unit)
pfmc_test(test_outputs LABELS cli)
pfmc_test(test_export LABELS cli)
add_dependencies(test_export pfmc)
add_dependencies(test_outputs pfmc)
pfmc_test(test_configs LABELS cli)
add_dependencies(test_configs pfmc)

# Each kernel object defines nothing global but its kernel table: no inline
# function, template or static constructor compiled for a wider instruction
# set can be picked by the linker for baseline code. (AddressSanitizer's
# __odr_asan markers, one per global, and the reference to the C++ exception
# personality its instrumentation brings are not code and are passed over.)
foreach(isa generic avx2 avx512)
  add_test(NAME lanes.${isa}_object_exports_only_its_kernel_table
    COMMAND sh -c "out=$(nm -C --defined-only \"$1\" | awk '$2 ~ /[A-Z]/ && $3 !~ /^(__odr_asan|DW[.]ref[.]__gxx_personality)/') && echo \"$out\" && test \"$(echo \"$out\" | wc -l)\" -eq 1 && echo \"$out\" | grep -q ' pfmc::lanes::${isa}::kKernels$'" sh $<TARGET_OBJECTS:pfmc_lanes_${isa}>
    COMMAND_EXPAND_LISTS)
  set_tests_properties(lanes.${isa}_object_exports_only_its_kernel_table PROPERTIES LABELS unit)
endforeach()

# The docs name only code that exists: docs/model.md's map from each equation
# to its function, and docs/extending.md's recipes.
add_test(NAME docs.model_map_names_real_functions
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_doc_names.py ${PROJECT_SOURCE_DIR} docs/model.md
          "**The step and where each equation lives.**")
add_test(NAME docs.extending_names_real_code
  COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/check_doc_names.py ${PROJECT_SOURCE_DIR} docs/extending.md)
set_tests_properties(docs.model_map_names_real_functions docs.extending_names_real_code PROPERTIES LABELS unit)
pfmc_test(test_extending LABELS unit)
