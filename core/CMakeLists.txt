# The lane kernels, built once per instruction set (core/lanes.hpp): generic
# (a double per lane, the baseline flags), AVX2 and AVX-512. -mavx512f alone
# enables fused multiply-adds, so -ffp-contract=off is part of each set's
# flags here as well as at the top level: no build of these files may round
# differently from the scalar code.
set(PFMC_LANES_FLAGS_generic -ffp-contract=off)
set(PFMC_LANES_FLAGS_avx2 -mavx2 -ffp-contract=off)
set(PFMC_LANES_FLAGS_avx512 -mavx512f -mavx512dq -mavx512vl -mavx512bw -ffp-contract=off)
set(PFMC_LANES_OBJECTS "")
foreach(isa generic avx2 avx512)
  add_library(pfmc_lanes_${isa} OBJECT lanes_kernels.cpp)
  target_include_directories(pfmc_lanes_${isa} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(pfmc_lanes_${isa} PRIVATE PFMC_LANES_ISA=${isa})
  # -Wno-psabi: the vector helpers are always inlined, no vector crosses a call.
  target_compile_options(pfmc_lanes_${isa} PRIVATE ${PFMC_LANES_FLAGS_${isa}} -Wno-psabi)
  target_link_libraries(pfmc_lanes_${isa} PRIVATE pfmc_warnings)
  # Outside link-time optimisation, so that the link step never compiles
  # anything with these files' instruction sets as its default; the kernels are
  # called through pointers, nothing is lost.
  set_target_properties(pfmc_lanes_${isa} PROPERTIES INTERPROCEDURAL_OPTIMIZATION OFF)
  list(APPEND PFMC_LANES_OBJECTS $<TARGET_OBJECTS:pfmc_lanes_${isa}>)
endforeach()

add_library(pfmc_core
  terrain.cpp
  obstacle_field.cpp
  route.cpp
  random.cpp
  svv.cpp
  formation.cpp
  vehicle.cpp
  wind.cpp
  energy.cpp
  lanes.cpp
  step.cpp
  simulate.cpp
  ${PFMC_LANES_OBJECTS}
)
add_library(pfmc::core ALIAS pfmc_core)
target_include_directories(pfmc_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pfmc_core PUBLIC Eigen3::Eigen Boost::headers PRIVATE pfmc_warnings)
