find_package(Catch2 2 REQUIRED)
include(Catch)

# What the tests check exported files with and genusmap itself does not need: the glTF animation
# player (support/gltf_player.h). A test-only library, never installed.
add_library(genusmap_test_support STATIC support/gltf_player.cpp)
target_include_directories(genusmap_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(genusmap_test_support PUBLIC genusmap::io)

# Every *_test.cpp here is part of the suite: adding a test file is adding it.
file(GLOB genusmap_test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(genusmap_tests test_main.cpp ${genusmap_test_sources})
target_link_libraries(genusmap_tests PRIVATE genusmap::engine genusmap::io genusmap_test_support assimp::assimp Catch2::Catch2
                      nlohmann_json::nlohmann_json)
target_compile_definitions(genusmap_tests PRIVATE
  GENUSMAP_SHARED_MESHES="${PROJECT_SOURCE_DIR}/../shared/meshes"
  GENUSMAP_TOOL="$<TARGET_FILE:genusmap>"
  GENUSMAP_CLIENTS="${CMAKE_CURRENT_SOURCE_DIR}/clients"
  GENUSMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  GENUSMAP_FUZZ_REGRESSIONS="${PROJECT_SOURCE_DIR}/fuzz/regressions")
add_dependencies(genusmap_tests genusmap)
# The libraries' headers every test file includes are parsed once, into a precompiled header.
target_precompile_headers(genusmap_tests PRIVATE <catch2/catch.hpp> <nlohmann/json.hpp> <Eigen/Core>
                          <Eigen/Geometry> <tbb/parallel_for.h> <algorithm> <cmath> <filesystem> <map>
                          <random> <string> <vector>)
# Catch2's runner is compiled once and checks nothing of ours: keep it cheap to build (and out of the
# precompiled header, which its CATCH_CONFIG_MAIN must precede).
set_source_files_properties(test_main.cpp PROPERTIES COMPILE_OPTIONS "-O0;-g0;-fno-sanitize=all"
                                                     SKIP_PRECOMPILE_HEADERS ON)
# The tests on the shared meshes (tag [suite]) carry the label `shared`: the sanitizer pass of
# scripts/test.sh leaves them to the optimised pass (under ASan at -O1 they are two thirds of its
# time) and runs every other test, the fuzz targets and the malformed-input corpus.
catch_discover_tests(genusmap_tests TEST_SPEC "[suite]" PROPERTIES LABELS shared)
# The Slurm tests (tag [slurm]) start a one-node cluster of their own (scripts/slurm_cluster.sh):
# label `slurm`, also left to the optimised pass.
catch_discover_tests(genusmap_tests TEST_SPEC "[slurm]" PROPERTIES LABELS slurm)
# Hidden tests (tag [.]) are measurements run by hand (e.g. `genusmap_tests "[large]"`), not part of
# the suite: a TEST_SPEC would otherwise include them.
catch_discover_tests(genusmap_tests TEST_SPEC "~[suite]~[slurm]~[.]")

# The installed package: a separate project finds genusmap and links genusmap::engine and ::io.
# Under the sanitizers the consumer is instrumented too, as the installed libraries are.
set(genusmap_package_cxx_flags "")
set(genusmap_package_link_flags "")
if(GENUSMAP_SANITIZE)
  set(genusmap_package_cxx_flags "-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined")
  set(genusmap_package_link_flags "-fsanitize=address,undefined")
endif()
add_test(NAME "package: a consumer project builds against the installed genusmap"
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/package/run.sh ${CMAKE_BINARY_DIR}
          ${CMAKE_CURRENT_BINARY_DIR}/package "${CMAKE_CXX_COMPILER}" "${CMAKE_BUILD_TYPE}"
          "${genusmap_package_cxx_flags}" "${genusmap_package_link_flags}")

# libgenusmap_io carries its own tinygltf with hidden symbols (io/tinygltf.h): it must neither take a
# tinygltf symbol from another library of the process (Assimp's libdraco has a different tinygltf
# under the same names) nor offer its own to them.
add_test(NAME "package: libgenusmap_io neither imports nor exports tinygltf symbols"
  COMMAND sh -c "nm -DC \"$1\" | grep -E ' [A-Za-z] tinygltf::' && exit 1; nm -DC \"$1\" | grep -q ' genusmap::io::load_gltf_model' || exit 1"
          sh $<TARGET_FILE:genusmap_io>)
