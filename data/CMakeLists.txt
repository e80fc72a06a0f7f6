# Shipped parameters, embedded into the library at build time so the binary works from any
# working directory and when installed.
set(UKFPANO_DEFAULT_FILES calibration.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${UKFPANO_DEFAULT_FILES})
file(READ calibration.json UKFPANO_CALIBRATION_JSON)
configure_file(embedded_defaults.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/embedded_defaults.cpp @ONLY)
add_library(ukfpano_defaults STATIC ${CMAKE_CURRENT_BINARY_DIR}/embedded_defaults.cpp)
set_target_properties(ukfpano_defaults PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_features(ukfpano_defaults PRIVATE cxx_std_20)
