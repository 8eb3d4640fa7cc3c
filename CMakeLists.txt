cmake_minimum_required(VERSION 3.13)
project(map_builder)

# MAP_BUILDER_CORE_ONLY builds the ROS-free core, its tools and its tests with plain CMake (no
# catkin, no ROS): used for sanitizer and fuzzing builds and for quick core iterations.
option(MAP_BUILDER_CORE_ONLY "Build only the ROS-free core, its tools and tests" OFF)
option(MAP_BUILDER_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)
if(MAP_BUILDER_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 REQUIRED)
find_package(octomap REQUIRED)
find_package(fcl REQUIRED)
find_package(assimp REQUIRED)
find_package(Coin REQUIRED)
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)
find_package(sdformat12 REQUIRED)
find_package(console_bridge REQUIRED)
find_package(urdfdom REQUIRED)
# Heightmaps: GDAL tells images from DEMs and reads DEMs, FreeImage reads images, as in Gazebo 11.
find_package(GDAL REQUIRED)
find_path(FREEIMAGE_INCLUDE_DIR FreeImage.h)
find_library(FREEIMAGE_LIBRARY freeimage)
if(NOT FREEIMAGE_INCLUDE_DIR OR NOT FREEIMAGE_LIBRARY)
  message(FATAL_ERROR "FreeImage not found (Debian package libfreeimage-dev)")
endif()
find_package(tinyxml2 REQUIRED)
# The load cache's content hashes: XXH3-128 (Debian package libxxhash-dev).
find_path(XXHASH_INCLUDE_DIR xxhash.h)
find_library(XXHASH_LIBRARY xxhash)
if(NOT XXHASH_INCLUDE_DIR OR NOT XXHASH_LIBRARY)
  message(FATAL_ERROR "xxHash not found (Debian package libxxhash-dev)")
endif()

set(MB_ROS_COMPONENTS roscpp nodelet pluginlib roslib std_msgs geometry_msgs nav_msgs visualization_msgs
    octomap_msgs message_generation)

if(NOT MAP_BUILDER_CORE_ONLY)
  find_package(catkin REQUIRED COMPONENTS ${MB_ROS_COMPONENTS})

  add_message_files(DIRECTORY msg FILES GridSpec.msg Grid3D.msg ProbabilityGrid.msg)
  add_service_files(DIRECTORY srv FILES SetGrid.srv MapOutput.srv SaveMap.srv FitGrid.srv)
  generate_messages(DEPENDENCIES std_msgs geometry_msgs)

  catkin_package(
    INCLUDE_DIRS include
    LIBRARIES map_builder_maps map_builder_loaders map_builder_ros
    CATKIN_DEPENDS roscpp nodelet std_msgs geometry_msgs nav_msgs visualization_msgs octomap_msgs message_runtime
    DEPENDS OCTOMAP EIGEN3
  )
  set(MB_LIB_DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  set(MB_BIN_DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
else()
  set(MB_LIB_DESTINATION lib)
  set(MB_BIN_DESTINATION bin)
endif()
# scripts/ are the repository's own commands (demo, tests, benchmarks), not package executables.
#catkin_lint: ignore uninstalled_script

# ---------------------------------------------------------------- ROS-free core
# Three libraries split by what they depend on (see doc/layout.md). Each folder's private headers
# live in its internal/ subfolder and are found through src/, which no installed target exports.
macro(mb_core_library name)
  add_library(${name} ${ARGN})
  target_include_directories(${name} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    PRIVATE ${PROJECT_SOURCE_DIR}/src)
  set_target_properties(${name} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endmacro()

# The maps: grids, voxelisation, OctoMaps, 2D projection and map files. Eigen, OctoMap and zlib only.
file(GLOB MB_MAPS_SOURCES CONFIGURE_DEPENDS
  ${PROJECT_SOURCE_DIR}/src/geometry/*.cpp ${PROJECT_SOURCE_DIR}/src/voxel/*.cpp
  ${PROJECT_SOURCE_DIR}/src/octomap/*.cpp ${PROJECT_SOURCE_DIR}/src/build/*.cpp
  ${PROJECT_SOURCE_DIR}/src/io/*.cpp ${PROJECT_SOURCE_DIR}/src/util/*.cpp)
mb_core_library(map_builder_maps ${MB_MAPS_SOURCES})
target_link_libraries(map_builder_maps PUBLIC Eigen3::Eigen octomap octomath Threads::Threads PRIVATE ZLIB::ZLIB)

# The model loaders and the settings that select them: every third-party parser lives here.
file(GLOB_RECURSE MB_LOADERS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/loaders/*.cpp)
mb_core_library(map_builder_loaders ${MB_LOADERS_SOURCES} src/map_builder_config.cpp)
target_link_libraries(map_builder_loaders PUBLIC map_builder_maps
  PRIVATE assimp::assimp Coin::Coin sdformat12::sdformat12 console_bridge::console_bridge
  urdfdom::urdfdom_model GDAL::GDAL ${FREEIMAGE_LIBRARY} tinyxml2::tinyxml2 ${XXHASH_LIBRARY} ${CMAKE_DL_LIBS})
target_include_directories(map_builder_loaders SYSTEM PRIVATE ${FREEIMAGE_INCLUDE_DIR} ${XXHASH_INCLUDE_DIR})

# The FCL reference voxeliser: linked by the tests and the benchmark only, never installed. Static, so
# the installed benchmark carries it rather than needing a library the install space lacks.
mb_core_library(map_builder_reference STATIC src/reference/fcl_voxelizer.cpp)
target_link_libraries(map_builder_reference PUBLIC map_builder_maps PRIVATE fcl)

# Tools that need no roscore, and the load worker every loading process starts.
foreach(tool map_builder_archive map_builder_cli map_builder_load_worker)
  add_executable(${tool} src/tools/${tool}.cpp)
  target_link_libraries(${tool} map_builder_loaders)
  install(TARGETS ${tool} RUNTIME DESTINATION ${MB_BIN_DESTINATION})
endforeach()
# Where findLoadWorker() looks after the folders beside the library and the program.
target_compile_definitions(map_builder_loaders PRIVATE
  MAP_BUILDER_LOAD_WORKER_INSTALLED="${CMAKE_INSTALL_PREFIX}/${MB_BIN_DESTINATION}/map_builder_load_worker"
  MAP_BUILDER_LOAD_WORKER_BUILT="$<TARGET_FILE:map_builder_load_worker>")

# The Python module (python/): off under the sanitizers, whose runtime an interpreter does not load.
option(MAP_BUILDER_PYTHON "Build the Python module map_builder_py (Debian: pybind11-dev, python3-numpy)" ON)
if(MAP_BUILDER_PYTHON AND NOT MAP_BUILDER_SANITIZE)
  set(MB_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/map_builder_py)
  add_subdirectory(python)
endif()

file(GLOB MB_CORE_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/core/*.cpp)
# The steering's shared/ folder lies beside the real checkout, not beside a workspace's package
# folder, which may be a link to the checkout or a folder of links to its files.
get_filename_component(MB_REAL_PACKAGE_XML ${PROJECT_SOURCE_DIR}/package.xml REALPATH)
get_filename_component(MB_REAL_SOURCE_DIR ${MB_REAL_PACKAGE_XML} DIRECTORY)
set(MB_TEST_DEFINITIONS
  MAP_BUILDER_SOURCE_DIR="${MB_REAL_SOURCE_DIR}"
  MAP_BUILDER_SHARED_DIR="${MB_REAL_SOURCE_DIR}/../shared")

# ---------------------------------------------------------------- ROS layer
if(NOT MAP_BUILDER_CORE_ONLY)
  include_directories(include ${catkin_INCLUDE_DIRS})

  file(GLOB MB_ROS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/ros/*.cpp)
  add_library(map_builder_ros ${MB_ROS_SOURCES})
  target_link_libraries(map_builder_ros map_builder_loaders ${catkin_LIBRARIES})
  add_dependencies(map_builder_ros ${PROJECT_NAME}_generate_messages_cpp ${catkin_EXPORTED_TARGETS})

  add_library(map_builder_nodelet src/nodes/map_builder_nodelet.cpp)
  target_link_libraries(map_builder_nodelet map_builder_ros ${catkin_LIBRARIES})

  add_executable(map_builder_node src/nodes/map_builder_node.cpp)
  target_link_libraries(map_builder_node map_builder_ros ${catkin_LIBRARIES})

  add_executable(map_builder_saver src/nodes/map_builder_saver.cpp)
  target_link_libraries(map_builder_saver map_builder_ros ${catkin_LIBRARIES})

  # The benchmark times the node's own message serialisation (no roscore needed); its JSON report is
  # written with nlohmann-json (header-only).
  find_package(nlohmann_json 3 REQUIRED)
  file(GLOB MB_BENCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*.cpp)
  add_executable(map_builder_bench ${MB_BENCH_SOURCES})
  target_link_libraries(map_builder_bench map_builder_ros map_builder_reference nlohmann_json::nlohmann_json
    ${catkin_LIBRARIES})

  install(TARGETS map_builder_maps map_builder_loaders map_builder_ros map_builder_nodelet
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  install(TARGETS map_builder_node map_builder_saver map_builder_bench RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
  install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
  install(DIRECTORY launch config models DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
  install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

  if(CATKIN_ENABLE_TESTING)
    find_package(rostest REQUIRED)
    catkin_add_gtest(test_core ${MB_CORE_TESTS})
    add_dependencies(test_core map_builder_load_worker)
    target_link_libraries(test_core map_builder_loaders map_builder_reference ZLIB::ZLIB GDAL::GDAL
      ${FREEIMAGE_LIBRARY} sdformat12::sdformat12)
    target_include_directories(test_core PRIVATE ${PROJECT_SOURCE_DIR}/src)
    target_include_directories(test_core SYSTEM PRIVATE ${FREEIMAGE_INCLUDE_DIR})
    target_compile_definitions(test_core PRIVATE ${MB_TEST_DEFINITIONS})

    file(GLOB MB_ROS_TESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/ros/*.cpp)
    if(MB_ROS_TESTS)
      catkin_add_gtest(test_ros ${MB_ROS_TESTS})
      target_link_libraries(test_ros map_builder_ros ${catkin_LIBRARIES})
      target_compile_definitions(test_ros PRIVATE ${MB_TEST_DEFINITIONS})
    endif()

    file(GLOB MB_ROSTEST_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/rostest/*.cpp)
    foreach(src ${MB_ROSTEST_SOURCES})
      get_filename_component(name ${src} NAME_WE)
      add_executable(${name} EXCLUDE_FROM_ALL ${src})
      target_link_libraries(${name} map_builder_ros map_builder_reference ${catkin_LIBRARIES} ${GTEST_LIBRARIES})
      target_compile_definitions(${name} PRIVATE ${MB_TEST_DEFINITIONS})
      add_dependencies(tests ${name})
    endforeach()
    file(GLOB MB_ROSTESTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/test/rostest/*.test)
    foreach(t ${MB_ROSTESTS})
      add_rostest(${t})
    endforeach()
  endif()
else()
  find_package(GTest REQUIRED)
  enable_testing()
  # catkin_lint evaluates both branches and sees the catkin branch's test_core first.
  #catkin_lint: ignore_once order_violation
  add_executable(test_core ${MB_CORE_TESTS})
  target_link_libraries(test_core map_builder_loaders map_builder_reference ZLIB::ZLIB GDAL::GDAL ${FREEIMAGE_LIBRARY}
    sdformat12::sdformat12 GTest::gtest)
  target_include_directories(test_core PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_include_directories(test_core SYSTEM PRIVATE ${FREEIMAGE_INCLUDE_DIR})
  target_compile_definitions(test_core PRIVATE ${MB_TEST_DEFINITIONS})
  add_dependencies(test_core map_builder_load_worker)
  add_test(NAME test_core COMMAND test_core)
endif()
