# File-format plugins. A shared library, so that every plugin's self-registration runs at load
# time (a static archive would let the linker drop plugin objects nothing refers to by name).
add_library(genusmap_io SHARED
  mesh_io.cpp
  assimp_reader.cpp
  obj_writer.cpp
  off_writer.cpp
  ply_writer.cpp
  gltf_writer.cpp
  gltf_morph_writer.cpp
  morph_scene.cpp
  gltf_morph_animation.cpp
)
# Added as each file lands: OpenSubdiv refinement of morph animations, PNG contact sheets.
foreach(plugin morph_refine preview)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${plugin}.cpp)
    target_sources(genusmap_io PRIVATE ${plugin}.cpp)
  endif()
endforeach()
add_library(genusmap::io ALIAS genusmap_io)
target_include_directories(genusmap_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:include/genusmap/io>)
target_link_libraries(genusmap_io
  PUBLIC genusmap::engine
  PRIVATE assimp::assimp TinyGLTF::TinyGLTF)
set_target_properties(genusmap_io PROPERTIES EXPORT_NAME io)
install(TARGETS genusmap_io EXPORT genusmapTargets)
# Public headers only: gltf_buffer.h (includes tiny_gltf.h) and text_output.h are internal.
install(FILES mesh_io.h morph_animation.h morph_export.h morph_scene.h morph_refine.h preview.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/genusmap/io)
