# The lane kernels, built once per vector instruction set (core/lanes.hpp);
# the generic set is the scalar code (lanes_scalar.cpp). No FMA in
# any of them: -ffp-contract=off (top level) and no -mfma, so that every build
# rounds like the scalar code.
set(PFMC_LANES_FLAGS_avx2 -mavx2)
set(PFMC_LANES_FLAGS_avx512 -mavx512f -mavx512dq -mavx512vl -mavx512bw)
set(PFMC_LANES_OBJECTS "")
foreach(isa avx2 avx512)
  add_library(pfmc_lanes_${isa} OBJECT lanes_kernels.cpp)
  target_include_directories(pfmc_lanes_${isa} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(pfmc_lanes_${isa} PRIVATE PFMC_LANES_ISA=${isa})
  # -Wno-psabi: the vector helpers are always inlined, no vector crosses a call.
  target_compile_options(pfmc_lanes_${isa} PRIVATE ${PFMC_LANES_FLAGS_${isa}} -Wno-psabi)
  target_link_libraries(pfmc_lanes_${isa} PRIVATE pfmc_warnings)
  list(APPEND PFMC_LANES_OBJECTS $<TARGET_OBJECTS:pfmc_lanes_${isa}>)
endforeach()

add_library(pfmc_core
  terrain.cpp
  random.cpp
  svv.cpp
  formation.cpp
  vehicle.cpp
  wind.cpp
  energy.cpp
  lanes.cpp
  lanes_scalar.cpp
  simulate.cpp
  ${PFMC_LANES_OBJECTS}
)
add_library(pfmc::core ALIAS pfmc_core)
target_include_directories(pfmc_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pfmc_core PUBLIC Eigen3::Eigen Boost::headers PRIVATE pfmc_warnings)
