cmake_minimum_required(VERSION 3.25)
project(skeletond VERSION 0.1.0 LANGUAGES CXX)

# Options. SKEL_CORE_ONLY builds core/ and its tests alone (Eigen and the standard library), which
# is how the sanitizer build runs; SKEL_SANITIZE adds AddressSanitizer and UBSan to everything.
option(SKEL_CORE_ONLY "Build only core/ and its tests" OFF)
option(SKEL_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(SKEL_WERROR "Treat warnings as errors" OFF)
option(SKEL_BUILD_TESTS "Build the tests" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align
                    -Woverloaded-virtual -Wimplicit-fallthrough)
if(SKEL_WERROR)
  add_compile_options(-Werror)
endif()
if(SKEL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)

# Where the shared real recordings live (tests skip when the folder is absent).
set(SKEL_SHARED_DATA_DIR "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder with the shared real recordings (mocap/, bvh/)")

add_subdirectory(core)
if(NOT SKEL_CORE_ONLY)
  find_package(tomlplusplus REQUIRED CONFIG)
  find_package(CLI11 REQUIRED CONFIG)
  add_subdirectory(daemon)
  add_subdirectory(tools)
endif()

if(SKEL_BUILD_TESTS)
  find_package(GTest REQUIRED CONFIG)
  include(CTest)
  enable_testing()
  add_subdirectory(tests)
endif()
