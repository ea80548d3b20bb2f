# File-format plugins. A shared library, so that every plugin's self-registration runs at load
# time (a static archive would let the linker drop plugin objects nothing refers to by name).
add_library(genusmap_io SHARED
  files.cpp
  mesh_io.cpp
  # The reader: declared sizes checked, Assimp run in the helper process, vertices welded.
  assimp_reader.cpp
  declared_sizes.cpp
  import_helper.cpp
  assimp_scene.cpp
  obj_writer.cpp
  off_writer.cpp
  ply_writer.cpp
  gltf_writer.cpp
  gltf_morph_target_writer.cpp
  morph_scene.cpp
  morph_parts.cpp
  gltf_morph_animation_writer.cpp
  gltf_compression.cpp
  # tinygltf's parser and writer with hidden symbols (see tinygltf.h).
  tinygltf_implementation.cpp
  gltf_loader.cpp
  gltf_morph_animation_reader.cpp
  textured_obj.cpp
)
# Added as each file lands: OpenSubdiv refinement of morph animations, PNG contact sheets.
foreach(plugin morph_refine preview landmark_file keyframe_obj_writer)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${plugin}.cpp)
    target_sources(genusmap_io PRIVATE ${plugin}.cpp)
  endif()
endforeach()
add_library(genusmap::io ALIAS genusmap_io)
# EXT_meshopt_compression's codecs (Debian's libmeshoptimizer-dev, 0.18).
find_package(meshoptimizer REQUIRED)
target_include_directories(genusmap_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:include/genusmap/io>)
target_link_libraries(genusmap_io
  PUBLIC genusmap::engine
  PRIVATE assimp::assimp nlohmann_json::nlohmann_json meshoptimizer::meshoptimizer)
set_target_properties(genusmap_io PROPERTIES EXPORT_NAME io)
install(TARGETS genusmap_io EXPORT genusmapTargets)

# The helper process in which the reader runs Assimp (import_helper.cpp). The reader looks for it
# beside the library (the build tree) and in libexec (an installed prefix, moved or not).
add_executable(genusmap_import import_helper_main.cpp)
target_link_libraries(genusmap_import PRIVATE genusmap_io)
file(RELATIVE_PATH genusmap_lib_to_libexec ${CMAKE_INSTALL_FULL_LIBDIR} ${CMAKE_INSTALL_FULL_LIBEXECDIR})
file(RELATIVE_PATH genusmap_libexec_to_lib ${CMAKE_INSTALL_FULL_LIBEXECDIR} ${CMAKE_INSTALL_FULL_LIBDIR})
target_compile_definitions(genusmap_io PRIVATE GENUSMAP_LIB_TO_LIBEXEC="${genusmap_lib_to_libexec}")
set_target_properties(genusmap_import PROPERTIES
  OUTPUT_NAME genusmap-import
  RUNTIME_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}
  INSTALL_RPATH "$ORIGIN/${genusmap_libexec_to_lib}")
install(TARGETS genusmap_import RUNTIME DESTINATION ${CMAKE_INSTALL_LIBEXECDIR})
# Public headers only: the reader's parts (assimp_scene.h, declared_sizes.h, import_helper.h), the
# glTF internals (gltf_buffer.h and gltf_loader.h include tiny_gltf.h) and text_output.h are not.
install(FILES files.h mesh_io.h morph_animation.h gltf_morph_animation_writer.h gltf_morph_animation_reader.h
              gltf_morph_target_writer.h morph_scene.h morph_parts.h morph_refine.h preview.h landmark_file.h
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/genusmap/io)
