cmake_minimum_required(VERSION 3.25)
project(genusmap VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GENUSMAP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GENUSMAP_BUILD_TESTS "Build the test suite" ON)
option(GENUSMAP_BUILD_BENCH "Build the benchmarks" ON)
option(GENUSMAP_FUZZ "Build the libFuzzer targets (clang only; see fuzz/)" OFF)
include(GNUInstallDirs)

add_compile_options(-Wall -Wextra)
# Nothing in genusmap reads errno after a math call; without it sqrt loops vectorise.
add_compile_options(-fno-math-errno)
if(GENUSMAP_SANITIZE)
  # -O1 as the sanitizers recommend: full speed is not the point, and -O2 with ASan compiles slowly.
  add_compile_options(-O1 -g1 -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# Debian's packages; see docs/design.md for the two packaging traps worked around here.
find_package(TBB REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(assimp REQUIRED)
# Debian's libtinygltf-dev: its header only; io/ compiles the parser itself (io/tinygltf.h says why).
find_package(TinyGLTF REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
# SHA-256 of the batch cache keys (libcrypto).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)

add_subdirectory(engine)
add_subdirectory(io)
add_subdirectory(tools)
if(GENUSMAP_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  add_subdirectory(tests/layers)
endif()
if(GENUSMAP_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(GENUSMAP_FUZZ AND EXISTS ${PROJECT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  add_subdirectory(fuzz)
endif()

# The CMake package: `cmake --install build --prefix P`, then find_package(genusmap) in another
# project gives genusmap::engine (all engine layers, or genusmap::core ... one by one) and genusmap::io
# (see tests/package/).
include(CMakePackageConfigHelpers)
set(GENUSMAP_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/genusmap)
# Relative RPATHs, so that an installed prefix can be moved and the tool still finds its libraries.
file(RELATIVE_PATH genusmap_bin_to_lib ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_LIBDIR})
set_target_properties(genusmap_io PROPERTIES INSTALL_RPATH "$ORIGIN")
set_target_properties(genusmap PROPERTIES INSTALL_RPATH "$ORIGIN/${genusmap_bin_to_lib}")
install(EXPORT genusmapTargets NAMESPACE genusmap:: DESTINATION ${GENUSMAP_CMAKE_DIR})
configure_package_config_file(cmake/genusmapConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/genusmapConfig.cmake INSTALL_DESTINATION ${GENUSMAP_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/genusmapConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/genusmapConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/genusmapConfigVersion.cmake
        DESTINATION ${GENUSMAP_CMAKE_DIR})
