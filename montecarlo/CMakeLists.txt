add_custom_target(pfmc_version
  COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -DIN=${CMAKE_CURRENT_SOURCE_DIR}/version.hpp.in
          -DOUT=${PROJECT_BINARY_DIR}/generated/montecarlo/version.hpp -DPROJECT_VERSION=${PROJECT_VERSION}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/version.cmake
  BYPRODUCTS ${PROJECT_BINARY_DIR}/generated/montecarlo/version.hpp
  COMMENT "pfmc version header")
add_library(pfmc_montecarlo
  config.cpp
  record.cpp
  record_fields.cpp
  dispersion.cpp
  campaign.cpp
  folder_lock.cpp
  merge.cpp
  sweep.cpp
)
add_library(pfmc::montecarlo ALIAS pfmc_montecarlo)
add_dependencies(pfmc_montecarlo pfmc_version)
target_include_directories(pfmc_montecarlo PUBLIC ${PROJECT_SOURCE_DIR} PRIVATE ${PROJECT_BINARY_DIR}/generated)
target_link_libraries(pfmc_montecarlo
  PUBLIC pfmc::core nlohmann_json::nlohmann_json TBB::tbb
  PRIVATE pfmc_warnings)

if(PFMC_MPI)
  add_library(pfmc_mpi mpi_runner.cpp)
  target_link_libraries(pfmc_mpi PUBLIC pfmc_montecarlo MPI::MPI_CXX PRIVATE pfmc_warnings)
  target_compile_definitions(pfmc_mpi PUBLIC PFMC_HAVE_MPI=1)
endif()
