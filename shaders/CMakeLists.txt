# GLSL -> SPIR-V at build time, embedded as uint32_t arrays (<name>_spv in <name>_spv.h).
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
set(UKFPANO_SHADERS composite collapse synth)
set(UKFPANO_SHADER_INCLUDES ${CMAKE_CURRENT_SOURCE_DIR}/geometry.glsl)
set(generated)
foreach(name ${UKFPANO_SHADERS})
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/${name}.comp)
  set(header ${CMAKE_CURRENT_BINARY_DIR}/${name}_spv.h)
  add_custom_command(
    OUTPUT ${header} ${CMAKE_CURRENT_BINARY_DIR}/${name}.spv
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.1 -o ${CMAKE_CURRENT_BINARY_DIR}/${name}.spv ${src}
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.1 --vn ${name}_spv -o ${header} ${src}
    DEPENDS ${src} ${UKFPANO_SHADER_INCLUDES}
    COMMENT "glslang: ${name}.comp -> SPIR-V"
    VERBATIM)
  list(APPEND generated ${header})
endforeach()
# Installed for callers that build their own pipeline (docs/shader-interface.md); synth.comp
# belongs to sim/, which is not installed.
set(UKFPANO_SPIRV_MODULES ${CMAKE_CURRENT_BINARY_DIR}/composite.spv)
add_custom_target(ukfpano_shader_headers DEPENDS ${generated})
add_library(ukfpano_shaders INTERFACE)
add_dependencies(ukfpano_shaders ukfpano_shader_headers)
target_include_directories(ukfpano_shaders INTERFACE ${CMAKE_CURRENT_BINARY_DIR})
set(UKFPANO_SPIRV_MODULES ${UKFPANO_SPIRV_MODULES} PARENT_SCOPE)
