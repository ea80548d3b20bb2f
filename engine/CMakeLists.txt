# The engine: mesh core and the paper's stages. Depends on Eigen and oneTBB (and OpenSubdiv, privately).
add_library(genusmap_engine SHARED
  mesh.cpp
  mesh_validation.cpp
  weld.cpp
  geometry.cpp
  procedural.cpp
  orientation.cpp
  morse_function.cpp
  reeb_graph.cpp
  saddle_pairing.cpp
  jacobi_loops.cpp
  genus_reduction.cpp
)
# Cross-parameterization stages (each added as its file lands).
foreach(stage silhouette base_partition landmarks patch_embedding spatial_index metamesh cross_parameterization implicit_morph morph subdivision)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}.cpp)
    target_sources(genusmap_engine PRIVATE ${stage}.cpp)
  endif()
endforeach()
add_library(genusmap::engine ALIAS genusmap_engine)
target_include_directories(genusmap_engine PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:include/genusmap/engine>)
target_link_libraries(genusmap_engine PUBLIC Eigen3::Eigen TBB::tbb)
# OpenSubdiv (Debian libosd-dev) for subdivision.cpp. Its CMake package config names a static
# libosdCPU.a that Debian does not ship, so the shared library is found directly.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/subdivision.cpp)
  find_library(GENUSMAP_OSD_CPU osdCPU REQUIRED)
  find_path(GENUSMAP_OSD_INCLUDE opensubdiv/far/topologyRefiner.h REQUIRED)
  target_include_directories(genusmap_engine PRIVATE ${GENUSMAP_OSD_INCLUDE})
  target_link_libraries(genusmap_engine PRIVATE ${GENUSMAP_OSD_CPU})
endif()
set_target_properties(genusmap_engine PROPERTIES EXPORT_NAME engine)
install(TARGETS genusmap_engine EXPORT genusmapTargets)
# Every engine header is public: the stage headers include one another and the helpers.
file(GLOB genusmap_engine_headers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.h)
install(FILES ${genusmap_engine_headers} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/genusmap/engine)
