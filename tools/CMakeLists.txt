add_executable(genusmap genusmap.cpp)
target_link_libraries(genusmap PRIVATE genusmap::io genusmap::engine CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb)
target_compile_definitions(genusmap PRIVATE GENUSMAP_VERSION="${PROJECT_VERSION}")
install(TARGETS genusmap)
