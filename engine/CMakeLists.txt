# The engine, in layers that follow the paper's pipeline. Each folder is one shared library whose
# include directory is the folder itself; a layer links only the layers below it, so a header
# that points up the pipeline is not on the include path and fails to compile.
#
#   core      mesh, validation, weld, geometry, exact predicates, spatial index, orientation,
#             procedural shapes, errors, parallel helpers              (Eigen, oneTBB)
#   numeric   cotangent weights, Laplacian assembly, sparse kernels and solvers      <- core
#   topology  Morse function, Reeb graph, saddle pairing, Jacobi loops, genus reduction
#                                                                        <- numeric, core
#   param     silhouette, base partition, landmarks, patch embedding, metamesh,
#             cross-parameterization                                       <- topology
#   morph     implicit functions, morph frames, subdivision (OpenSubdiv, privately) <- param
#
# genusmap::engine is all of them (what io/, tools/ and an installed consumer link).

# genusmap_engine_layer(NAME DEPENDS layer...): the library genusmap_NAME from NAME/*.cpp, its
# headers installed under include/genusmap/engine.
function(genusmap_engine_layer name)
  cmake_parse_arguments(PARSE_ARGV 1 layer "" "" "DEPENDS")
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  file(GLOB headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.h)
  set(target genusmap_${name})
  # A layer of headers alone (inline numerics) is an interface library.
  if(sources)
    add_library(${target} SHARED ${sources} ${headers})
    set(scope PUBLIC)
    set_target_properties(${target} PROPERTIES INSTALL_RPATH "$ORIGIN")
  else()
    add_library(${target} INTERFACE ${headers})
    set(scope INTERFACE)
  endif()
  add_library(genusmap::${name} ALIAS ${target})
  target_include_directories(${target} ${scope}
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/${name}>
    $<INSTALL_INTERFACE:include/genusmap/engine>)
  target_link_libraries(${target} ${scope} ${layer_DEPENDS})
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${name})
  install(TARGETS ${target} EXPORT genusmapTargets)
  install(FILES ${headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/genusmap/engine)
endfunction()

genusmap_engine_layer(core DEPENDS Eigen3::Eigen TBB::tbb)
genusmap_engine_layer(numeric DEPENDS genusmap_core)
genusmap_engine_layer(topology DEPENDS genusmap_numeric genusmap_core)
genusmap_engine_layer(param DEPENDS genusmap_topology)
genusmap_engine_layer(morph DEPENDS genusmap_param)
# OpenSubdiv (Debian libosd-dev) for subdivision.cpp. Its CMake package config names a static
# libosdCPU.a that Debian does not ship, so the shared library is found directly.
find_library(GENUSMAP_OSD_CPU osdCPU REQUIRED)
find_path(GENUSMAP_OSD_INCLUDE opensubdiv/far/topologyRefiner.h REQUIRED)
target_include_directories(genusmap_morph PRIVATE ${GENUSMAP_OSD_INCLUDE})
target_link_libraries(genusmap_morph PRIVATE ${GENUSMAP_OSD_CPU})

set(GENUSMAP_ENGINE_LAYERS genusmap_core genusmap_numeric genusmap_topology genusmap_param genusmap_morph
    PARENT_SCOPE)
add_library(genusmap_engine INTERFACE)
add_library(genusmap::engine ALIAS genusmap_engine)
target_link_libraries(genusmap_engine INTERFACE genusmap_morph genusmap_param genusmap_topology genusmap_numeric
                      genusmap_core)
set_target_properties(genusmap_engine PROPERTIES EXPORT_NAME engine)
install(TARGETS genusmap_engine EXPORT genusmapTargets)

# portable_math.cpp: every rounding as IEEE-754 prescribes, whatever -march a build adds (no fused
# multiply-add), so its functions give the same bits on every machine.
set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/core/portable_math.cpp PROPERTIES COMPILE_OPTIONS
                            -ffp-contract=off)
