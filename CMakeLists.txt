# The compiled engine, cuik.core._engine (C++17, nanobind), built by scikit-build-core
# when cuik is installed: `pip install .` needs only pip and a C++ compiler.
cmake_minimum_required(VERSION 3.15...3.30)
project(cuik_engine LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()

find_package(Python 3.11 COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                OUTPUT_STRIP_TRAILING_WHITESPACE OUTPUT_VARIABLE nanobind_ROOT)
find_package(nanobind CONFIG REQUIRED)

# NOMINSIZE: optimise the engine for speed, not size (nanobind's default is -Os)
nanobind_add_module(_engine NB_STATIC NOMINSIZE src/engine/module.cpp)

# The interval operations rely on IEEE 754 as written: each + - * / and sqrt correctly
# rounded, no contraction of a*b + c into a fused multiply-add (it would change results
# against the numpy reference), no reassociation (`x + 0.0`, `(|x| + 2^52) - 2^52` mean
# something). So: never -ffast-math, and contraction off explicitly (GCC contracts by
# default where the target has FMA). -fno-math-errno changes no result; it lets sqrt inline.
if(MSVC)
  target_compile_options(_engine PRIVATE /fp:precise)
else()
  target_compile_options(_engine PRIVATE -ffp-contract=off -fno-fast-math -fno-math-errno)
endif()

install(TARGETS _engine LIBRARY DESTINATION cuik/core)
