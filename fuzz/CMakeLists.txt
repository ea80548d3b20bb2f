# libFuzzer targets (clang only), built and run by scripts/fuzz.sh. The engine and io libraries are
# instrumented as well, so that coverage guides the fuzzers through them and AddressSanitizer and
# UndefinedBehaviorSanitizer check them.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "GENUSMAP_FUZZ needs clang's libFuzzer: configure with CXX=clang++")
endif()
if(GENUSMAP_BUILD_TESTS OR GENUSMAP_BUILD_BENCH)
  message(FATAL_ERROR "GENUSMAP_FUZZ instruments the libraries for the fuzz targets alone: configure with "
                      "-DGENUSMAP_BUILD_TESTS=OFF -DGENUSMAP_BUILD_BENCH=OFF (scripts/fuzz.sh does)")
endif()

set(genusmap_fuzz_sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
foreach(library ${GENUSMAP_ENGINE_LAYERS} genusmap_io)
  target_compile_options(${library} PRIVATE -fsanitize=fuzzer-no-link ${genusmap_fuzz_sanitizers})
  target_link_options(${library} PRIVATE -fsanitize=address,undefined)
endforeach()

# The command-line tool links the instrumented libraries too, so that a whole build still links.
target_link_options(genusmap PRIVATE -fsanitize=address,undefined)
target_link_options(genusmap_import PRIVATE -fsanitize=address,undefined)
# The import runs in that helper process, as it does for the tool: a loader that crashes or leaks
# on a malformed file takes only the helper with it.

foreach(target fuzz_import fuzz_loops)
  add_executable(${target} ${target}.cpp)
  target_link_libraries(${target} PRIVATE genusmap::io genusmap::engine TBB::tbb)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer ${genusmap_fuzz_sanitizers})
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
  add_dependencies(${target} genusmap_import)
endforeach()

# The starting corpora: procedural meshes in every format genusmap writes, and loop-target inputs.
add_executable(fuzz_seeds fuzz_seeds.cpp)
target_link_libraries(fuzz_seeds PRIVATE genusmap::io genusmap::engine assimp::assimp)
target_compile_options(fuzz_seeds PRIVATE ${genusmap_fuzz_sanitizers})
target_link_options(fuzz_seeds PRIVATE -fsanitize=address,undefined)
