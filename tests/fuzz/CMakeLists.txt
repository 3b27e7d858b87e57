# libFuzzer targets (PFMC_FUZZ=ON, clang): scripts/fuzz.sh runs them.
add_executable(fuzz_config fuzz_config.cpp)
target_link_libraries(fuzz_config PRIVATE pfmc::montecarlo)
target_link_options(fuzz_config PRIVATE -fsanitize=fuzzer)
target_compile_definitions(fuzz_config PRIVATE PFMC_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
