# Standalone consumer of the installed package (also built inside the ukfpano tree):
#   cmake -S examples/embed_stage -B build-example -DCMAKE_PREFIX_PATH=<ukfpano prefix>
cmake_minimum_required(VERSION 3.25)
project(ukfpano_embed_stage LANGUAGES CXX)

if(NOT TARGET ukfpano::render)
  find_package(ukfpano CONFIG REQUIRED)
endif()
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)

set(headers)
foreach(name grade tone)
  set(header ${CMAKE_CURRENT_BINARY_DIR}/${name}_spv.h)
  add_custom_command(OUTPUT ${header}
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.1 --vn ${name}_spv -o ${header}
      ${CMAKE_CURRENT_SOURCE_DIR}/${name}.comp
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}.comp
    COMMENT "glslang: ${name}.comp -> SPIR-V" VERBATIM)
  list(APPEND headers ${header})
endforeach()

add_executable(embed_stage main.cpp ${headers})
target_include_directories(embed_stage PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(embed_stage PRIVATE ukfpano::render)
target_compile_features(embed_stage PRIVATE cxx_std_20)
if(COMMAND ukfpano_warnings)
  ukfpano_warnings(embed_stage)
  target_compile_options(embed_stage PRIVATE -Wno-missing-field-initializers)
endif()
