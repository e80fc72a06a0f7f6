find_package(GTest REQUIRED)
include(GoogleTest)
find_package(PkgConfig REQUIRED)
include(UkfpanoOpenCV)
pkg_check_modules(MATIO_TESTS REQUIRED IMPORTED_TARGET matio)

string(REPLACE "," ";" UKFPANO_SANITIZE_LIST "${UKFPANO_SANITIZE}")
set(UKFPANO_TEST_DATA_DEFAULT "${PROJECT_SOURCE_DIR}/../shared/data")

# The flags every test program compiles with (the precompiled header's target too: a PCH is
# only used by compilations with the same definitions and options).
function(ukfpano_test_flags target)
  target_link_libraries(${target} PRIVATE ukfpano::filter ukfpano::io GTest::gtest_main)
  target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  set(cli "ukfpano-not-built")  # UKFPANO_BUILD_CLI off: no test runs it
  if(UKFPANO_BUILD_CLI)
    set(cli "$<TARGET_FILE:ukfpano>")
  endif()
  target_compile_definitions(${target} PRIVATE
    UKFPANO_TEST_DATA_DEFAULT="${UKFPANO_TEST_DATA_DEFAULT}"
    UKFPANO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    UKFPANO_CLI="${cli}")
  ukfpano_warnings(${target})
  # The programs' own code is set-up and checks; the libraries under test keep the preset's
  # optimisation. -O1 builds them in about two thirds of -O3's time (CI builds every test).
  # Not -O0: with gcc it builds slower still (Eigen's inline code is all emitted); with clang
  # and the sanitizers it builds in half the time, but the header templates the programs
  # instantiate then run 3-15x slower (the sanitizer stage's tests: 179 -> 517 s).
  target_compile_options(${target} PRIVATE $<$<CONFIG:Release>:-O1>)
  # Under the sanitizers the programs keep AddressSanitizer but not UndefinedBehaviorSanitizer,
  # whose checks double the time clang takes to build Eigen-heavy test code (test_smoother.cpp:
  # 24 s with both, 15 s with ASan alone). The libraries under test keep both.
  if("undefined" IN_LIST UKFPANO_SANITIZE_LIST)
    target_compile_options(${target} PRIVATE -fno-sanitize=undefined)
  endif()
endfunction()

# The headers nearly every test program parses, precompiled once: GoogleTest and Eigen alone
# take 3-5 s a file to parse, and CI compiles the 28 programs twice (gcc, clang).
add_library(ukfpano_test_pch OBJECT test_pch.cpp)
ukfpano_test_flags(ukfpano_test_pch)
target_precompile_headers(ukfpano_test_pch PRIVATE
  <gtest/gtest.h> <Eigen/Core> <Eigen/Geometry> <cmath> <filesystem> <fstream> <string>
  <vector>)

# ukfpano_test(NAME [LIBS lib...]): one test program from NAME.cpp.
function(ukfpano_test name)
  cmake_parse_arguments(T "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cpp)
  ukfpano_test_flags(${name})
  target_link_libraries(${name} PRIVATE ${T_LIBS})
  target_precompile_headers(${name} REUSE_FROM ukfpano_test_pch)
endfunction()

# ukfpano_tests(NAME LABELS label... [FILTER gtest-filter]): the tests of program NAME that
# match FILTER (default: all) become ctest tests with these labels:
#   unit     library code in-process          cli      runs the ukfpano program (release only)
#   gpu      needs a Vulkan device            dataset  reads ../shared/data (UKFPANO_DATA)
#   slow     over ~10 s in Release, or ~7 s under the sanitizers where another test runs the
#            same code there: sweeps over the ESE650 sets
#            and the 10^4-10^6-step stress runs; CI runs them once, in the Release stage
#   install  cmake --install and outside projects built against it
function(ukfpano_tests name)
  cmake_parse_arguments(T "" "FILTER" "LABELS" ${ARGN})
  set(filter "*")
  if(T_FILTER)
    set(filter "${T_FILTER}")
  endif()
  # One discovery per program (each run of a program under the sanitizers costs about a
  # second of build time); a ctest include file, run after the discovered tests are defined,
  # labels the tests that match each group's filter (tests/gtest_filter_groups.cmake).
  # gtest_discover_tests' PROPERTIES could not carry a list of labels (LABELS a;b) anyway.
  set(labels_file ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  get_property(discovered GLOBAL PROPERTY UKFPANO_DISCOVERED)
  if(NOT name IN_LIST discovered)
    set_property(GLOBAL APPEND PROPERTY UKFPANO_DISCOVERED ${name})
    # NO_PRETTY_VALUES: the parameters are named by the tests; their printed bytes (padding
    # included) would make the test names differ from build to build.
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 NO_PRETTY_VALUES TEST_LIST ${name}_tests)
    file(WRITE ${labels_file} "include(${CMAKE_CURRENT_SOURCE_DIR}/gtest_filter_groups.cmake)\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${labels_file})
  endif()
  file(APPEND ${labels_file}
    "ukfpano_label_group(\"\${${name}_tests}\" \"${filter}\" \"${T_LABELS}\")\n")
endfunction()

# The program's cli test groups run the ukfpano program: it is built first. Without it
# (UKFPANO_BUILD_CLI off) those groups are left to the label filter (the asan test preset
# excludes label cli).
function(ukfpano_needs_cli name)
  if(UKFPANO_BUILD_CLI)
    add_dependencies(${name} ukfpano)
  endif()
endfunction()

ukfpano_test(test_core)
ukfpano_tests(test_core LABELS unit)
ukfpano_test(test_quaternion)
ukfpano_tests(test_quaternion LABELS unit)
ukfpano_test(test_ukf)
ukfpano_tests(test_ukf LABELS unit)
ukfpano_test(test_orientation_filter LIBS ukfpano::sim)
ukfpano_tests(test_orientation_filter LABELS unit)
ukfpano_test(test_filter_stress)
ukfpano_tests(test_filter_stress LABELS unit FILTER "-FilterStress.MillionSteps*")
ukfpano_tests(test_filter_stress LABELS unit slow FILTER "FilterStress.MillionSteps*")
ukfpano_test(test_smoother LIBS ukfpano::sim)
# The error comparison on a long simulation: 8.5 s under the sanitizers, where the smoother's
# other tests run the same code on shorter ones.
ukfpano_tests(test_smoother LABELS unit FILTER "-Smoother.SmoothedErrorIsBelowTheFilteredOne")
ukfpano_tests(test_smoother LABELS unit slow FILTER "Smoother.SmoothedErrorIsBelowTheFilteredOne")
ukfpano_test(test_simulator LIBS ukfpano::sim)
ukfpano_tests(test_simulator LABELS unit)
ukfpano_test(test_faults LIBS ukfpano::sim)
ukfpano_tests(test_faults LABELS unit FILTER "-FaultsRealData*")
ukfpano_tests(test_faults LABELS unit dataset FILTER "FaultsRealData.*")
ukfpano_tests(test_faults LABELS unit dataset slow FILTER "FaultsRealDataSweep.*")
ukfpano_test(test_loaders LIBS PkgConfig::MATIO_TESTS)
ukfpano_tests(test_loaders LABELS unit)
ukfpano_test(test_cam_stream LIBS PkgConfig::MATIO_TESTS)
ukfpano_tests(test_cam_stream LABELS unit)
ukfpano_test(test_frame_source LIBS ukfpano::media ukfpano::opencv_codecs)
ukfpano_tests(test_frame_source LABELS unit FILTER "-FrameSourceKarma.*")
ukfpano_tests(test_frame_source LABELS unit dataset FILTER "FrameSourceKarma.*")
ukfpano_test(test_gpmf)
ukfpano_needs_cli(test_gpmf)
ukfpano_tests(test_gpmf LABELS unit FILTER "-GpmfKarma*")
ukfpano_tests(test_gpmf LABELS unit dataset FILTER "GpmfKarma.*")
ukfpano_tests(test_gpmf LABELS cli dataset FILTER "GpmfKarmaCli.*")
ukfpano_test(test_real_data)
ukfpano_tests(test_real_data LABELS unit dataset slow)
ukfpano_test(test_render LIBS ukfpano::render ukfpano::sim)
# The brute-force check of the binning against every pixel: 7 s under the sanitizers.
ukfpano_tests(test_render LABELS unit gpu FILTER "-Binning.ListsEveryFrameThatCoversAPixel")
ukfpano_tests(test_render LABELS unit gpu slow FILTER "Binning.ListsEveryFrameThatCoversAPixel")
ukfpano_test(test_stream_stitch LIBS ukfpano::render ukfpano::sim)
ukfpano_tests(test_stream_stitch LABELS unit gpu)
ukfpano_test(test_render_stress LIBS ukfpano::render ukfpano::sim)
ukfpano_tests(test_render_stress LABELS unit gpu FILTER "-RenderStress.TenThousandFrames*")
ukfpano_tests(test_render_stress LABELS unit gpu slow FILTER "RenderStress.TenThousandFrames*")
ukfpano_test(test_photometric LIBS ukfpano::align ukfpano::render ukfpano::media ukfpano::sim)
ukfpano_tests(test_photometric LABELS unit
  FILTER "-Compensation.Gpu*:Compensation.Identity*:*Set8Exposure.*")
ukfpano_tests(test_photometric LABELS unit gpu dataset slow FILTER "*Set8Exposure.*")
ukfpano_tests(test_photometric LABELS unit gpu FILTER "Compensation.Gpu*:Compensation.Identity*")
ukfpano_test(test_multiband LIBS ukfpano::render ukfpano::sim)
ukfpano_tests(test_multiband LABELS unit FILTER "-MultibandGpu.*")
ukfpano_tests(test_multiband LABELS unit gpu FILTER "MultibandGpu.*")
ukfpano_test(test_stitch LIBS ukfpano::render ukfpano::sim)
ukfpano_tests(test_stitch LABELS unit)
ukfpano_test(test_roundtrip LIBS ukfpano::render ukfpano::media ukfpano::sim)
ukfpano_tests(test_roundtrip LABELS unit gpu dataset
  FILTER "-RoundTrip/SynthRoundTrip.*/fisheye:RoundTrip/SynthRoundTrip.*/radtan")
ukfpano_tests(test_roundtrip LABELS unit gpu dataset slow
  FILTER "RoundTrip/SynthRoundTrip.*/fisheye:RoundTrip/SynthRoundTrip.*/radtan")
ukfpano_test(test_lens_file LIBS ukfpano::media)
ukfpano_tests(test_lens_file LABELS unit)
ukfpano_test(test_alignment LIBS ukfpano::align ukfpano::media ukfpano::sim)
ukfpano_tests(test_alignment LABELS unit
  FILTER "-TimeAlignment.RecoversKnownOffsetsOnViconSets:TimeAlignment.FindsTheSharedFixtureOffset:TimeAlignment.RefusesWhenTheCameraDoesNotMove:TimeAlignment.RecoversAKnownOffsetThroughEveryCameraModel")
ukfpano_tests(test_alignment LABELS unit dataset slow FILTER "TimeAlignment.FindsTheSharedFixtureOffset")
ukfpano_tests(test_alignment LABELS unit slow FILTER "TimeAlignment.RefusesWhenTheCameraDoesNotMove")
ukfpano_tests(test_alignment LABELS unit slow
  FILTER "TimeAlignment.RecoversAKnownOffsetThroughEveryCameraModel")
ukfpano_tests(test_alignment LABELS unit dataset slow
  FILTER "TimeAlignment.RecoversKnownOffsetsOnViconSets")

ukfpano_test(test_imu_to_camera LIBS ukfpano::align ukfpano::media ukfpano::sim
  ukfpano::opencv_codecs)
# The estimate from synthesised frames, karma's and the exact-pairs sweep take 18-32 s each
# under the sanitizers: slow, so they run once, in the release stage.
ukfpano_tests(test_imu_to_camera LABELS unit
  FILTER "-ImuToCameraFrames.*:ImuToCameraKarma.*:ImuToCameraEstimate.RecoversMappings*")
ukfpano_tests(test_imu_to_camera LABELS unit slow FILTER "ImuToCameraEstimate.RecoversMappings*")
ukfpano_tests(test_imu_to_camera LABELS unit dataset slow
  FILTER "ImuToCameraFrames.*:ImuToCameraKarma.*")

ukfpano_test(test_registration LIBS ukfpano::align ukfpano::sim)
# Under the sanitizers the zoom refusal and the thread-count sweep take 18 and 9 s of the
# registration's 60: they run in the release stage, the refinement itself in both.
ukfpano_tests(test_registration LABELS unit
  FILTER "-FrameAgreement.True*:Registration.ZoomingFrames*:Registration.IsDeterministic*")
ukfpano_tests(test_registration LABELS unit slow
  FILTER "Registration.ZoomingFrames*:Registration.IsDeterministic*")
ukfpano_tests(test_registration LABELS unit slow FILTER "FrameAgreement.True*")
# The set-8 targets score with the bench harness (bench/), built with the program or the
# benchmarks; every one of them is slow.
if(TARGET ukfpano_bench)
  ukfpano_test(test_registration_set8 LIBS ukfpano::align ukfpano::sim ukfpano_bench)
  ukfpano_tests(test_registration_set8 LABELS unit dataset slow)
endif()
ukfpano_test(test_frame_digest LIBS ukfpano::align ukfpano::sim)
# Two batched-digest tests run the same batching: the time-offset one (9 s under the
# sanitizers) in the release stage only.
ukfpano_tests(test_frame_digest LABELS unit FILTER "-FrameDigest.BatchedDigestGivesTheTimeOffset*")
ukfpano_tests(test_frame_digest LABELS unit slow FILTER "FrameDigest.BatchedDigestGivesTheTimeOffset*")
ukfpano_test(test_self_calibration LIBS ukfpano::align ukfpano::media ukfpano::opencv)
ukfpano_needs_cli(test_self_calibration)
# The two refusals at the gate are quick; every case that runs the calibration is slow.
ukfpano_tests(test_self_calibration LABELS unit dataset
  FILTER "SelfCalibration.RefusesWhenTheCameraBarelyTurns:SelfCalibration.RefusesARoll*")
ukfpano_tests(test_self_calibration LABELS unit dataset slow
  FILTER "SelfCalibration.*:-SelfCalibration.RefusesWhenTheCameraBarelyTurns:SelfCalibration.RefusesARoll*")
ukfpano_tests(test_self_calibration LABELS cli dataset slow FILTER "SelfCalibrationCli.*")
if(UKFPANO_BUILD_CLI)
  ukfpano_test(test_cli LIBS PkgConfig::MATIO_TESTS)
  add_dependencies(test_cli ukfpano)
  ukfpano_tests(test_cli LABELS cli
    FILTER "-Cli.EstimateOnRealDataReportsFaultsAndAccuracy:Cli.DemoRunsWithoutInputFiles")
  ukfpano_tests(test_cli LABELS cli slow FILTER "Cli.DemoRunsWithoutInputFiles")
  ukfpano_tests(test_cli LABELS cli dataset FILTER "Cli.EstimateOnRealDataReportsFaultsAndAccuracy")
  ukfpano_test(test_cli_render LIBS ukfpano::render ukfpano::media ukfpano::sim
    ukfpano::opencv_codecs PkgConfig::MATIO_TESTS)
  add_dependencies(test_cli_render ukfpano)
  ukfpano_tests(test_cli_render LABELS cli gpu
    FILTER "-CliRender.AlignReportsTheFixtureOffsetAndRenderUsesIt:CliRender.RunGoesFromRawImuAndFramesToAPanorama:CliRender.RunRefusesLensOutWhenTheLensIsGiven:CliRender.RefineWrites*:CliRender.AlignFindsTheAxesOfAnImuMountedTurned:CliRender.AlignWarnsWhenThePanLeavesTheImuAxesOpen:CliRender.Karma*")
  ukfpano_tests(test_cli_render LABELS cli gpu dataset slow FILTER "CliRender.Karma*")
  ukfpano_tests(test_cli_render LABELS cli dataset slow
    FILTER "CliRender.AlignFindsTheAxesOfAnImuMountedTurned")
  ukfpano_tests(test_cli_render LABELS cli slow FILTER "CliRender.AlignWarnsWhenThePanLeavesTheImuAxesOpen")
  ukfpano_tests(test_cli_render LABELS cli gpu dataset
    FILTER "CliRender.RunGoesFromRawImuAndFramesToAPanorama:CliRender.RunRefusesLensOutWhenTheLensIsGiven")
  ukfpano_tests(test_cli_render LABELS cli gpu dataset slow FILTER "CliRender.RefineWrites*")
  ukfpano_tests(test_cli_render LABELS cli gpu dataset slow
    FILTER "CliRender.AlignReportsTheFixtureOffsetAndRenderUsesIt")
endif()
ukfpano_test(test_bad_inputs LIBS ukfpano::media ukfpano::opencv_codecs PkgConfig::MATIO_TESTS)
ukfpano_needs_cli(test_bad_inputs)
# The loader sweep runs in-process (under the sanitizers too); the command sweep, 200 runs of
# the program, is the CLI's contract (one line, exit 2, no output) and runs in Release only:
# under the sanitizers it took 124 s of the stage's 350 test-seconds.
ukfpano_tests(test_bad_inputs LABELS unit FILTER "-EveryCommand/BadCommandInputs.*")
ukfpano_tests(test_bad_inputs LABELS cli slow FILTER "EveryCommand/BadCommandInputs.*")

# The embedding example, in-tree, with the validation layer required.
add_test(NAME EmbedStage.InTree COMMAND embed_stage --require-validation)
set_tests_properties(EmbedStage.InTree PROPERTIES LABELS "gpu")
# cmake --install, then outside projects built against the installed package.
add_test(NAME Install.ConsumersBuildAndRun
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_consumer/run.sh ${PROJECT_BINARY_DIR}
    ${PROJECT_SOURCE_DIR} ${CMAKE_CXX_COMPILER})
set_tests_properties(Install.ConsumersBuildAndRun PROPERTIES LABELS "install")
