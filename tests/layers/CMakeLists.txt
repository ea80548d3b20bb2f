# The engine's layers are enforced by the build: a source of layer L sees only the headers of L and
# of the layers below it. Each probe below is a one-line source compiled with one layer's usage
# requirements; the probes that include a header from above must fail to compile (WILL_FAIL), and
# each has a twin including a header from its own layer or below, which must compile, so a failure
# can only come from the include path.
#
# probe name          layer it links     header it includes   expected
set(genusmap_layer_probes
  "core_sees_numeric      genusmap_core      cotangent.h          fail"
  "core_sees_topology     genusmap_core      morse_function.h     fail"
  "core_sees_itself       genusmap_core      mesh_validation.h    pass"
  "numeric_sees_topology  genusmap_numeric   reeb_graph.h         fail"
  "numeric_sees_core      genusmap_numeric   mesh.h               pass"
  "topology_sees_param    genusmap_topology  silhouette.h         fail"
  "topology_sees_numeric  genusmap_topology  cotangent.h          pass"
  "param_sees_morph       genusmap_param     morph.h              fail"
  "param_sees_topology    genusmap_param     jacobi_loops.h       pass"
  "morph_sees_io          genusmap_morph     mesh_io.h            fail"
  "morph_sees_param       genusmap_morph     cross_parameterization.h pass")
foreach(probe IN LISTS genusmap_layer_probes)
  string(REGEX REPLACE " +" ";" fields "${probe}")
  list(GET fields 0 name)
  list(GET fields 1 layer)
  list(GET fields 2 header)
  list(GET fields 3 expected)
  set(source ${CMAKE_CURRENT_BINARY_DIR}/${name}.cpp)
  file(CONFIGURE OUTPUT ${source} CONTENT "#include \"${header}\"\nint main() { return 0; }\n")
  add_executable(layer_probe_${name} EXCLUDE_FROM_ALL ${source})
  target_link_libraries(layer_probe_${name} PRIVATE ${layer})
  if(expected STREQUAL "fail")
    set(test_name "layers: a source of ${layer} cannot include ${header}")
  else()
    set(test_name "layers: a source of ${layer} includes ${header}")
  endif()
  add_test(NAME "${test_name}"
           COMMAND ${CMAKE_COMMAND} --build ${CMAKE_BINARY_DIR} --target layer_probe_${name})
  if(expected STREQUAL "fail")
    set_tests_properties("${test_name}" PROPERTIES WILL_FAIL TRUE)
  endif()
  # Probes compile one at a time: they share the build tree's ninja log.
  set_tests_properties("${test_name}" PROPERTIES RESOURCE_LOCK genusmap_build_tree LABELS layers)
endforeach()
