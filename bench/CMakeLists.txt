# Throughput benchmarks: they print figures and ratios against baselines measured in the same run,
# and never fail a build. Run: build/bench/mesh_core_bench
add_executable(mesh_core_bench mesh_core_bench.cpp)
target_link_libraries(mesh_core_bench PRIVATE genusmap::io genusmap::engine TBB::tbb)

add_executable(topology_bench topology_bench.cpp)
target_link_libraries(topology_bench PRIVATE genusmap::io genusmap::engine TBB::tbb)
target_compile_definitions(topology_bench PRIVATE GENUSMAP_SHARED_MESHES="${PROJECT_SOURCE_DIR}/../shared/meshes")

add_executable(genus_reduction_bench genus_reduction_bench.cpp)
target_link_libraries(genus_reduction_bench PRIVATE genusmap::engine TBB::tbb)
target_include_directories(genus_reduction_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)

add_executable(morse_function_bench morse_function_bench.cpp)
target_link_libraries(morse_function_bench PRIVATE genusmap::io genusmap::engine TBB::tbb)
target_compile_definitions(morse_function_bench PRIVATE GENUSMAP_SHARED_MESHES="${PROJECT_SOURCE_DIR}/../shared/meshes")

if(EXISTS ${PROJECT_SOURCE_DIR}/engine/cross_parameterization.cpp)
  add_executable(map_bench map_bench.cpp)
  target_link_libraries(map_bench PRIVATE genusmap::engine TBB::tbb)
endif()
