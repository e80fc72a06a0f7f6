find_package(GTest REQUIRED)
include(GoogleTest)

set(UKFPANO_TEST_DATA_DEFAULT "${PROJECT_SOURCE_DIR}/../shared/data")

function(ukfpano_test name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_link_libraries(${name} PRIVATE ukfpano::filter ukfpano::io GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    UKFPANO_TEST_DATA_DEFAULT="${UKFPANO_TEST_DATA_DEFAULT}"
    UKFPANO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    UKFPANO_CLI="$<TARGET_FILE:ukfpano>")
  ukfpano_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

ukfpano_test(test_quaternion)
ukfpano_test(test_ukf)
ukfpano_test(test_orientation_filter)
target_link_libraries(test_orientation_filter PRIVATE ukfpano::sim)
ukfpano_test(test_filter_stress)
ukfpano_test(test_simulator)
target_link_libraries(test_simulator PRIVATE ukfpano::sim)
ukfpano_test(test_faults)
target_link_libraries(test_faults PRIVATE ukfpano::sim)
ukfpano_test(test_loaders)
ukfpano_test(test_cli)
add_dependencies(test_cli ukfpano)
ukfpano_test(test_real_data)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MATIO_TESTS REQUIRED IMPORTED_TARGET matio)
target_link_libraries(test_loaders PRIVATE PkgConfig::MATIO_TESTS)
target_link_libraries(test_cli PRIVATE PkgConfig::MATIO_TESTS)
ukfpano_test(test_render)
target_link_libraries(test_render PRIVATE ukfpano::render ukfpano::sim)
ukfpano_test(test_roundtrip)
target_link_libraries(test_roundtrip PRIVATE ukfpano::render ukfpano::media ukfpano::sim)
ukfpano_test(test_cli_render)
add_dependencies(test_cli_render ukfpano)
target_link_libraries(test_cli_render PRIVATE ukfpano::render ukfpano::media ukfpano::sim
  PkgConfig::MATIO_TESTS)
ukfpano_test(test_alignment)
target_link_libraries(test_alignment PRIVATE ukfpano::align ukfpano::media ukfpano::sim)

# The embedding example, in-tree, with the validation layer required.
add_test(NAME EmbedStage.InTree COMMAND embed_stage --require-validation)
# cmake --install, then outside projects built against the installed package.
add_test(NAME Install.ConsumersBuildAndRun
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer/run.sh ${PROJECT_BINARY_DIR}
    ${PROJECT_SOURCE_DIR} ${CMAKE_CXX_COMPILER})
ukfpano_test(test_bad_inputs)
add_dependencies(test_bad_inputs ukfpano)
target_link_libraries(test_bad_inputs PRIVATE ukfpano::media PkgConfig::MATIO_TESTS)
ukfpano_test(test_render_stress)
target_link_libraries(test_render_stress PRIVATE ukfpano::render ukfpano::sim)
