# OpenMesh and Draco stay private to this module (STYLE.md rule 2).
# tinygltf before draco on the link line (DEPENDENCIES.md trap 2) via cad2sg_gltf_draco.
cad2sg_module(converters PUBLIC_DEPS cad2sg::graph
  PRIVATE_DEPS cad2sg_gltf_draco OpenMeshCore OpenMeshTools nlohmann_json::nlohmann_json
               Threads::Threads)
cad2sg_module_tests(converters DEPS cad2sg::converters cad2sg::importers)
