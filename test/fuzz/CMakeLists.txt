# Stand-alone build of the libFuzzer targets (scripts/fuzz drives it): the core of the parent
# project compiled with clang's fuzzer instrumentation and ASan + UBSan, one executable per target.
#   CC=clang CXX=clang++ cmake -S test/fuzz -B build && cmake --build build
cmake_minimum_required(VERSION 3.10)
project(map_builder_fuzz CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "libFuzzer needs clang: configure with CXX=clang++ (Debian package clang)")
endif()

# The parent's core libraries and its dependencies, as the package itself builds them.
set(MAP_BUILDER_CORE_ONLY ON CACHE BOOL "" FORCE)
set(MAP_BUILDER_SANITIZE ON CACHE BOOL "" FORCE)
get_filename_component(MB_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
add_subdirectory(${MB_ROOT} map_builder EXCLUDE_FROM_ALL)
foreach(lib map_builder_maps map_builder_loaders)
  target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link)
endforeach()

foreach(target fuzz_archive_reader fuzz_model_loader)
  add_executable(${target} ${target}.cpp)
  target_compile_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined -fno-omit-frame-pointer)
  target_link_libraries(${target} map_builder_loaders)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer,address,undefined)
endforeach()
