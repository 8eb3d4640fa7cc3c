# The Python module of the core (map_builder_py): a pybind11 extension over map_builder_loaders.
# Built into <build>/python/map_builder_py/, importable with that folder's parent on PYTHONPATH;
# `pip install ./python` builds and installs it into a venv (python/pyproject.toml).
find_package(Python3 COMPONENTS Interpreter Development REQUIRED)
find_package(pybind11 CONFIG REQUIRED)

pybind11_add_module(map_builder_py_core ${CMAKE_CURRENT_SOURCE_DIR}/src/module.cpp)
set_target_properties(map_builder_py_core PROPERTIES OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${MB_PYTHON_PACKAGE_DIR})
target_link_libraries(map_builder_py_core PRIVATE map_builder_loaders)
add_dependencies(map_builder_py_core map_builder_load_worker)
foreach(file __init__.py __init__.pyi py.typed)
  configure_file(${CMAKE_CURRENT_SOURCE_DIR}/map_builder_py/${file} ${MB_PYTHON_PACKAGE_DIR}/${file} COPYONLY)
endforeach()
if(SKBUILD)
  install(TARGETS map_builder_py_core LIBRARY DESTINATION map_builder_py COMPONENT python)
  # Beside _core, where findLoadWorker() looks first.
  install(TARGETS map_builder_load_worker RUNTIME DESTINATION map_builder_py COMPONENT python)
  install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/map_builder_py/ DESTINATION map_builder_py COMPONENT python)
endif()
