# libFuzzer targets (clang only), built and run by scripts/fuzz.sh. The engine and io libraries are
# instrumented as well, so that coverage guides the fuzzers through them and AddressSanitizer and
# UndefinedBehaviorSanitizer check them.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "GENUSMAP_FUZZ needs clang's libFuzzer: configure with CXX=clang++")
endif()
# The instrumented libraries are for the fuzz targets, and for the tests of a sanitizer build (CI builds
# one tree for both); timings of them would mislead.
if(GENUSMAP_BUILD_BENCH OR (GENUSMAP_BUILD_TESTS AND NOT GENUSMAP_SANITIZE))
  message(FATAL_ERROR "GENUSMAP_FUZZ instruments the libraries for the fuzz targets: configure with "
                      "-DGENUSMAP_BUILD_BENCH=OFF and either -DGENUSMAP_BUILD_TESTS=OFF (scripts/fuzz.sh does) "
                      "or -DGENUSMAP_SANITIZE=ON (scripts/test.sh does)")
endif()

set(genusmap_fuzz_sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
foreach(library ${GENUSMAP_ENGINE_LAYERS} genusmap_io)
  # A layer of headers alone compiles into the libraries that include it.
  get_target_property(type ${library} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    continue()
  endif()
  target_compile_options(${library} PRIVATE -fsanitize=fuzzer-no-link ${genusmap_fuzz_sanitizers})
  target_link_options(${library} PRIVATE -fsanitize=address,undefined)
endforeach()

# The command-line tool links the instrumented libraries too, so that a whole build still links.
target_link_options(genusmap PRIVATE -fsanitize=address,undefined)
target_link_options(genusmap_import PRIVATE -fsanitize=address,undefined)
# The import runs in that helper process, as it does for the tool: a loader that crashes or leaks
# on a malformed file takes only the helper with it.

# One executable per fuzz/<target>.cpp; scripts/fuzz.sh builds and runs the same list (and
# fuzz_manifest, below).
set(genusmap_fuzz_targets fuzz_import fuzz_loops fuzz_landmark_file fuzz_morph_gltf)
foreach(target ${genusmap_fuzz_targets})
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE genusmap::io genusmap::engine TBB::tbb)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer ${genusmap_fuzz_sanitizers})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  add_dependencies(${target} genusmap_import)
endforeach()

# The batch manifest reader of the tool (tools/batch_manifest.cpp, a static library the genusmap
# executable links), instrumented like the libraries, and its target: manifests parsed, no job run.
target_compile_options(genusmap_batch_manifest PRIVATE -fsanitize=fuzzer-no-link ${genusmap_fuzz_sanitizers})
add_executable(fuzz_manifest fuzz_manifest.cpp)
target_link_libraries(fuzz_manifest PRIVATE genusmap_batch_manifest)
target_compile_options(fuzz_manifest PRIVATE -fsanitize=fuzzer ${genusmap_fuzz_sanitizers})
target_link_options(fuzz_manifest PRIVATE -fsanitize=fuzzer,address,undefined)

# The starting corpora: procedural meshes in every format genusmap writes, loop-target inputs,
# landmark files and glTF morphs.
add_executable(fuzz_seeds fuzz_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE genusmap::io genusmap::engine assimp::assimp)
target_compile_options(fuzz_seeds PRIVATE ${genusmap_fuzz_sanitizers})
target_link_options(fuzz_seeds PRIVATE -fsanitize=address,undefined)
