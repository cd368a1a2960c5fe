# OpenCASCADE, tinygltf and Draco stay private to this module (STYLE.md rule 2).
cad2sg_module(importers PUBLIC_DEPS cad2sg::graph
  PRIVATE_DEPS cad2sg_occt cad2sg_gltf_draco FastFloat::fast_float nlohmann_json::nlohmann_json
               Threads::Threads)
cad2sg_module_tests(importers DEPS cad2sg::importers cad2sg_occt)
if(CAD2SG_FUZZ)
  add_subdirectory(fuzz)
endif()
