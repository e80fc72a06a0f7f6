# The Python module `ukfpano` (docs/python.md): nanobind bindings over the same libraries the
# CLI links, built by scikit-build-core (`pip install .`, pyproject.toml) with UKFPANO_PYTHON
# on. Only the component `python` goes into the wheel: the extension, the package's
# pure-Python part and the type stubs.
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
if(NOT nanobind_DIR)
  execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
    OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_DIR)
endif()
find_package(nanobind CONFIG REQUIRED)

# NOMINSIZE: the bindings at the build's -O3, not nanobind's default -Os (estimate's batch
# loop runs here). NB_STATIC: libnanobind linked in, no second shared object to ship.
nanobind_add_module(ukfpano_python NB_STATIC NOMINSIZE
  src/module.cpp
  src/arrays.cpp
  src/filter_bindings.cpp
  src/io_bindings.cpp
  src/render_bindings.cpp
  src/align_bindings.cpp
)
set_target_properties(ukfpano_python PROPERTIES OUTPUT_NAME _ukfpano)
target_link_libraries(ukfpano_python PRIVATE ukfpano::filter ukfpano::io ukfpano::render
  ukfpano::align ukfpano::media)
ukfpano_warnings(ukfpano_python)
# Two unity batches: each parses nanobind, Eigen and the library headers once, and the two
# run side by side on CI's 2 cores.
set_target_properties(ukfpano_python PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 3)
# Warnings: the bindings get the project's -Wall -Wextra -Wpedantic (-Werror in the presets
# and in pyproject.toml). nanobind's own sources (its nanobind-static target) are not written
# to that set and are not ours to fix, so that target alone gets no warning flags and -w.
target_compile_options(nanobind-static PRIVATE -w)

# EXCLUDE_FROM_ALL: `cmake --install` installs what it did without the module (README);
# scikit-build-core asks for the component by name.
install(TARGETS ukfpano_python LIBRARY DESTINATION ukfpano COMPONENT python EXCLUDE_FROM_ALL)
# media loads OpenCV's image and video codecs from beside the module (media/CMakeLists.txt).
install(TARGETS ukfpano_codecs_module LIBRARY DESTINATION ukfpano COMPONENT python
  EXCLUDE_FROM_ALL)
install(FILES ukfpano/__init__.py DESTINATION ukfpano COMPONENT python EXCLUDE_FROM_ALL)
# Type stubs from the installed module, so editors complete it (nanobind's stubgen).
nanobind_add_stub(ukfpano_python_stub INSTALL_TIME
  MODULE ukfpano._ukfpano
  OUTPUT ukfpano/_ukfpano.pyi
  MARKER_FILE ukfpano/py.typed
  PYTHON_PATH "."
  COMPONENT python
  EXCLUDE_FROM_ALL)
