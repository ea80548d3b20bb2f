# Throughput benchmarks: they print figures and ratios against baselines measured in the same run,
# and never fail a build. Run one: build/bench/mesh_core_bench. Run all of them on 10k, 100k and 1M
# faces, with one table and one JSON file: scripts/bench.sh (bench_suite, target bench_all).
# Every benchmark takes --faces N --repeats R --json FILE for the suite (bench_report.h).

# The engine's Laplace systems as Eigen matrices for the direct-solver baselines.
add_library(bench_laplacians STATIC laplacian_systems.cpp)
target_include_directories(bench_laplacians PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bench_laplacians PUBLIC genusmap::engine)

# Peer baseline for the Laplace solves: CHOLMOD (Debian libsuitesparse-dev), optional. Its headers
# live in include/suitesparse; its shared library brings AMD, METIS, BLAS and LAPACK along.
# Benchmarks link the static library cholmod_baseline when `if(TARGET cholmod_baseline)`; it
# defines GENUSMAP_HAVE_CHOLMOD for them.
find_library(GENUSMAP_CHOLMOD_LIBRARY cholmod)
find_path(GENUSMAP_CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
if(GENUSMAP_CHOLMOD_LIBRARY AND GENUSMAP_CHOLMOD_INCLUDE_DIR)
  message(STATUS "genusmap bench: CHOLMOD baseline (${GENUSMAP_CHOLMOD_LIBRARY})")
  add_library(cholmod_baseline STATIC cholmod_baseline.cpp)
  target_include_directories(cholmod_baseline PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} PRIVATE ${GENUSMAP_CHOLMOD_INCLUDE_DIR})
  target_link_libraries(cholmod_baseline PUBLIC Eigen3::Eigen PRIVATE ${GENUSMAP_CHOLMOD_LIBRARY})
  target_compile_definitions(cholmod_baseline INTERFACE GENUSMAP_HAVE_CHOLMOD)
else()
  message(STATUS "genusmap bench: skipping the CHOLMOD baseline (missing libsuitesparse-dev: libcholmod, suitesparse/cholmod.h)")
endif()

add_executable(mesh_core_bench mesh_core_bench.cpp)
target_link_libraries(mesh_core_bench PRIVATE genusmap::io genusmap::engine TBB::tbb nlohmann_json::nlohmann_json)

add_executable(topology_bench topology_bench.cpp)
target_link_libraries(topology_bench PRIVATE bench_laplacians genusmap::io genusmap::engine TBB::tbb nlohmann_json::nlohmann_json)
target_compile_definitions(topology_bench PRIVATE GENUSMAP_SHARED_MESHES="${PROJECT_SOURCE_DIR}/../shared/meshes")

add_executable(genus_reduction_bench genus_reduction_bench.cpp)
target_link_libraries(genus_reduction_bench PRIVATE genusmap::engine TBB::tbb nlohmann_json::nlohmann_json)
target_include_directories(genus_reduction_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)

add_executable(morse_function_bench morse_function_bench.cpp)
target_link_libraries(morse_function_bench PRIVATE bench_laplacians genusmap::io genusmap::engine TBB::tbb nlohmann_json::nlohmann_json)
target_compile_definitions(morse_function_bench PRIVATE GENUSMAP_SHARED_MESHES="${PROJECT_SOURCE_DIR}/../shared/meshes")
if(TARGET cholmod_baseline)
  target_link_libraries(morse_function_bench PRIVATE cholmod_baseline)
endif()

if(EXISTS ${PROJECT_SOURCE_DIR}/engine/param/cross_parameterization.cpp)
  add_executable(map_bench map_bench.cpp)
  target_link_libraries(map_bench PRIVATE bench_laplacians genusmap::engine TBB::tbb nlohmann_json::nlohmann_json)
  if(TARGET cholmod_baseline)
    target_link_libraries(map_bench PRIVATE cholmod_baseline)
  endif()
endif()

# Peer baseline for the morph bench: OpenVDB's level-set morph (Debian libopenvdb-dev), optional.
# Debian ships FindOpenVDB.cmake (no package config) in lib/<arch>/cmake/OpenVDB. Two traps:
# - the module find_package()s Boost iostreams and ZLIB as REQUIRED (a fatal configure error even
#   inside a QUIET search), and the OpenVDB headers include Boost, yet libopenvdb-dev depends on
#   neither libboost-iostreams-dev nor zlib1g-dev: check both first and skip without them;
# - the module sets BUILD_SHARED_LIBS and puts its own FindTBB/FindBlosc on the module path:
#   block() keeps those variables here (imported targets are per directory and survive it).
# Notices hidden in the block: FindOpenVDB's stray "COMPONENT = openvdb" and ImathConfig's alarming
# but harmless note that libPyImath (package python3-imath) is not installed.
# Other benches link the static library openvdb_peer when `if(TARGET openvdb_peer)`; it defines
# GENUSMAP_HAVE_OPENVDB_PEER for them.
find_path(GENUSMAP_OPENVDB_MODULE_DIR FindOpenVDB.cmake
  PATHS /usr /usr/local
  PATH_SUFFIXES lib/${CMAKE_LIBRARY_ARCHITECTURE}/cmake/OpenVDB lib/cmake/OpenVDB)
set(GENUSMAP_OPENVDB_PEER_MISSING "")
block(PROPAGATE GENUSMAP_OPENVDB_PEER_MISSING OpenVDB_VERSION)
  set(CMAKE_MESSAGE_LOG_LEVEL WARNING)
  if(NOT GENUSMAP_OPENVDB_MODULE_DIR)
    set(GENUSMAP_OPENVDB_PEER_MISSING "libopenvdb-dev (FindOpenVDB.cmake)")
  else()
    find_package(Boost QUIET COMPONENTS iostreams)
    find_package(ZLIB QUIET)
    if(NOT Boost_FOUND)
      list(APPEND GENUSMAP_OPENVDB_PEER_MISSING "libboost-iostreams-dev")
    endif()
    if(NOT ZLIB_FOUND)
      list(APPEND GENUSMAP_OPENVDB_PEER_MISSING "zlib1g-dev")
    endif()
    if(NOT GENUSMAP_OPENVDB_PEER_MISSING)
      list(PREPEND CMAKE_MODULE_PATH ${GENUSMAP_OPENVDB_MODULE_DIR})
      find_package(OpenVDB QUIET)
      if(NOT OpenVDB_FOUND)
        set(GENUSMAP_OPENVDB_PEER_MISSING "libopenvdb-dev (libopenvdb.so)")
      endif()
    endif()
  endif()
endblock()
if(GENUSMAP_OPENVDB_PEER_MISSING)
  string(REPLACE ";" ", " GENUSMAP_OPENVDB_PEER_MISSING "${GENUSMAP_OPENVDB_PEER_MISSING}")
  message(STATUS "genusmap bench: skipping the OpenVDB peer baseline (missing ${GENUSMAP_OPENVDB_PEER_MISSING})")
else()
  message(STATUS "genusmap bench: OpenVDB ${OpenVDB_VERSION} peer baseline (openvdb_peer, openvdb_peer_bench)")
  add_library(openvdb_peer STATIC openvdb_morph.cpp)
  target_include_directories(openvdb_peer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(openvdb_peer PUBLIC genusmap::engine PRIVATE OpenVDB::openvdb)
  target_compile_definitions(openvdb_peer INTERFACE GENUSMAP_HAVE_OPENVDB_PEER)

  add_executable(openvdb_peer_bench openvdb_peer_bench.cpp)
  target_link_libraries(openvdb_peer_bench PRIVATE openvdb_peer genusmap::io genusmap::engine TBB::tbb
    nlohmann_json::nlohmann_json)
endif()

# The morph (map + implicit functions + keyframes + animated GLB), with the OpenVDB peer when found.
if(EXISTS ${PROJECT_SOURCE_DIR}/engine/morph/morph.cpp)
  add_executable(morph_bench morph_bench.cpp)
  target_link_libraries(morph_bench PRIVATE genusmap::io genusmap::engine TBB::tbb nlohmann_json::nlohmann_json)
  target_compile_definitions(morph_bench PRIVATE GENUSMAP_SHARED_MESHES="${PROJECT_SOURCE_DIR}/../shared/meshes")
  if(TARGET openvdb_peer)
    target_link_libraries(morph_bench PRIVATE openvdb_peer)
  endif()
endif()

# Compact morph files: plain, KHR_mesh_quantization and EXT_meshopt_compression GLBs of one morph.
if(EXISTS ${PROJECT_SOURCE_DIR}/engine/morph/morph.cpp)
  add_executable(compression_bench compression_bench.cpp)
  target_link_libraries(compression_bench PRIVATE genusmap::io genusmap::engine TBB::tbb nlohmann_json::nlohmann_json)
  target_compile_definitions(compression_bench PRIVATE GENUSMAP_SHARED_MESHES="${PROJECT_SOURCE_DIR}/../shared/meshes")
endif()

# Landmark vertices: map + morph with 10 landmark pairs against the same pair without.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/landmarks_bench.cpp)
  add_executable(landmarks_bench landmarks_bench.cpp)
  target_link_libraries(landmarks_bench PRIVATE genusmap::io genusmap::engine TBB::tbb nlohmann_json::nlohmann_json)
endif()

# OpenSubdiv refinement throughput (refined faces per second); the suite runs it once when built.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/refine_bench.cpp)
  add_executable(refine_bench refine_bench.cpp)
  target_link_libraries(refine_bench PRIVATE genusmap::io genusmap::engine TBB::tbb nlohmann_json::nlohmann_json)
endif()

# The real pairs of the map-quality issue through the genusmap tool itself, one process per run
# (wall time and peak memory from wait4), with the OpenVDB peer's process when built.
add_executable(real_pairs_bench real_pairs_bench.cpp)
target_link_libraries(real_pairs_bench PRIVATE genusmap::io genusmap::engine TBB::tbb nlohmann_json::nlohmann_json)
target_compile_definitions(real_pairs_bench PRIVATE GENUSMAP_SHARED_MESHES="${PROJECT_SOURCE_DIR}/../shared/meshes"
  GENUSMAP_TOOL="$<TARGET_FILE:genusmap>")
add_dependencies(real_pairs_bench genusmap)
if(TARGET openvdb_peer_bench)
  target_compile_definitions(real_pairs_bench PRIVATE GENUSMAP_OPENVDB_PEER_BENCH="$<TARGET_FILE:openvdb_peer_bench>")
  add_dependencies(real_pairs_bench openvdb_peer_bench)
endif()

# The suite driver, and one target that builds it with every benchmark: scripts/bench.sh.
add_executable(bench_suite bench_suite.cpp)
target_link_libraries(bench_suite PRIVATE nlohmann_json::nlohmann_json)
add_custom_target(bench_all)
foreach(bench bench_suite mesh_core_bench topology_bench genus_reduction_bench morse_function_bench map_bench
        morph_bench compression_bench openvdb_peer_bench refine_bench landmarks_bench real_pairs_bench)
  if(TARGET ${bench})
    add_dependencies(bench_all ${bench})
  endif()
endforeach()
