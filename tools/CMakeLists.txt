# The batch manifest reader on its own, so that fuzz/fuzz_manifest.cpp parses manifests without
# linking the commands that run them.
add_library(genusmap_batch_manifest STATIC batch_manifest.cpp)
target_include_directories(genusmap_batch_manifest PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(genusmap_batch_manifest PUBLIC genusmap::io genusmap::engine nlohmann_json::nlohmann_json)

# One file per subcommand (commands.h), the options, loading and reports they share (cli_common.h).
add_executable(genusmap main.cpp cli_common.cpp info_command.cpp generate_command.cpp loops_command.cpp
                        map_command.cpp morph_command.cpp morph_parts.cpp refine_command.cpp batch_command.cpp batch_farm.cpp)
target_link_libraries(genusmap PRIVATE genusmap_batch_manifest genusmap::io genusmap::engine CLI11::CLI11
                      nlohmann_json::nlohmann_json TBB::tbb OpenSSL::Crypto)
target_compile_definitions(genusmap PRIVATE GENUSMAP_VERSION="${PROJECT_VERSION}")
# CLI11 and nlohmann::json are header-only and in every command file: parsed once.
target_precompile_headers(genusmap PRIVATE <CLI/CLI.hpp> <nlohmann/json.hpp> <Eigen/Core> <filesystem>
                          <iostream> <string> <vector>)
install(TARGETS genusmap)
