# Fix-ups for building ament packages against the ROS 2 Jazzy wheels of the Python package index
# (scripts/lib/ros2_env.sh passes this file as -DCMAKE_PROJECT_INCLUDE=...; the packages never
# include it, and a ROS 2 install from Debian packages or source needs none of it).
#
# The wheels' exported targets <pkg>::<pkg>__rosidl_generator_py carry the include folders of the
# machine that built them, /opt/python/cp311-cp311/include/python3.11 and
# /opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include, in their
# INTERFACE_INCLUDE_DIRECTORIES. Every package that generates Python interfaces depending on
# such a package links those targets, and CMake then refuses to generate:
#   Imported target "std_msgs::std_msgs__rosidl_generator_py" includes non-existent path ...
# At the end of configuring (before generating), this replaces those folders in every imported
# target of the top directory with this build's own Python and NumPy include folders (the same
# CPython 3.11 ABI, so compiling against them is what the wheels' builds did). Nothing outside the
# build tree is changed.

cmake_minimum_required(VERSION 3.19)  # cmake_language(DEFER)

function(_map_builder_fix_wheel_include_dirs)
  get_directory_property(_targets DIRECTORY "${CMAKE_SOURCE_DIR}" IMPORTED_TARGETS)
  set(_python_include "")
  foreach(_target IN LISTS _targets)
    get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
    if(NOT _dirs OR NOT _dirs MATCHES "/opt/python/")
      continue()
    endif()
    if(NOT _python_include)
      # Cached from rosidl_generator_py's own find_package(Python3 ... NumPy), so this is quick.
      find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module NumPy)
      set(_python_include ${Python3_INCLUDE_DIRS})
      set(_numpy_include ${Python3_NumPy_INCLUDE_DIRS})
    endif()
    set(_fixed "")
    foreach(_dir IN LISTS _dirs)
      if(_dir MATCHES "^/opt/python/.*/numpy/(_core/)?include$")
        list(APPEND _fixed ${_numpy_include})
      elseif(_dir MATCHES "^/opt/python/[^/]+/include/python[0-9.]+$")
        list(APPEND _fixed ${_python_include})
      else()
        list(APPEND _fixed "${_dir}")
      endif()
    endforeach()
    list(REMOVE_DUPLICATES _fixed)
    set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_fixed}")
    message(STATUS "ROS 2 wheels: include folders of ${_target} replaced by ${_fixed}")
  endforeach()
endfunction()

# Once per project, at the end of the top CMakeLists.txt.
get_property(_map_builder_fixup_deferred GLOBAL PROPERTY MAP_BUILDER_WHEEL_FIXUP_DEFERRED)
if(NOT _map_builder_fixup_deferred)
  set_property(GLOBAL PROPERTY MAP_BUILDER_WHEEL_FIXUP_DEFERRED TRUE)
  cmake_language(DEFER DIRECTORY "${CMAKE_SOURCE_DIR}" CALL _map_builder_fix_wheel_include_dirs)
endif()
