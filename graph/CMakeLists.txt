cad2sg_module(graph PUBLIC_DEPS glm::glm spdlog::spdlog fmt::fmt)
cad2sg_module_tests(graph DEPS cad2sg::graph)
