cmake_minimum_required(VERSION 3.22)
project(stereocal VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(STEREOCAL_WERROR "Treat warnings as errors" OFF)
option(STEREOCAL_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(STEREOCAL_TESTS "Build the tests" ON)

# Warnings live on an interface target that every module links PRIVATE.
add_library(stereocal_warnings INTERFACE)
target_compile_options(stereocal_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
if(STEREOCAL_WERROR)
  target_compile_options(stereocal_warnings INTERFACE -Werror)
endif()
if(STEREOCAL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # GCC 12's -Wmaybe-uninitialized gives false positives inside libstdc++ (std::regex,
  # std::function) once the sanitizers instrument the code; the Release build keeps the warning.
  target_compile_options(stereocal_warnings INTERFACE -Wno-maybe-uninitialized)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs calib3d features2d flann video)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(ZLIB REQUIRED)
include(cmake/Dependencies.cmake)

# Version string with the git revision, for calibration.json and summary.json.
execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE STEREOCAL_GIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT STEREOCAL_GIT)
  set(STEREOCAL_GIT "unknown")
endif()

if(STEREOCAL_TESTS)
  enable_testing()
  find_package(Catch2 REQUIRED)
  include(Catch)
endif()

add_subdirectory(core)
add_subdirectory(sim)
add_subdirectory(zhang)
add_subdirectory(selfcal)
add_subdirectory(eval)
add_subdirectory(apps)
if(STEREOCAL_TESTS)
  add_subdirectory(tests)
endif()
