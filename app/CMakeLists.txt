add_executable(pfmc main.cpp process.cpp)
target_link_libraries(pfmc PRIVATE pfmc::analysis CLI11::CLI11 pfmc_warnings)
if(PFMC_MPI)
  target_link_libraries(pfmc PRIVATE pfmc_mpi)
endif()
# Where analysis/plots.py lives, for the figures.
target_compile_definitions(pfmc PRIVATE PFMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The program lives at build/pfmc, as the README promises.
set_target_properties(pfmc PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
