# Throughput benchmarks: they print figures and ratios against baselines measured in the same run,
# and never fail a build. Run: build/bench/mesh_core_bench
add_executable(mesh_core_bench mesh_core_bench.cpp)
target_link_libraries(mesh_core_bench PRIVATE genusmap::io genusmap::engine TBB::tbb)
