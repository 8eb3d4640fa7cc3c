// The Python module of the ROS-free core (map_builder_py._core): load, fit, build, write files,
// read and write .map archives. Grids come back as NumPy views of the core's own buffers: each
// view keeps the C++ object that owns its bytes alive (pybind11's base handle), so nothing is
// copied and nothing dangles. The GIL is released around every long call (load, build, write).
// Errors are the core's typed errors with their messages (see errors_ below).

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <array>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "map_builder/build/grid_fitting.h"
#include "map_builder/build/map_building.h"
#include "map_builder/io/map_files.h"
#include "map_builder/io/probability_archive.h"
#include "map_builder/loaders/load_cache.h"
#include "map_builder/loaders/load_worker.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/loaders/scene.h"
#include "map_builder/octomap/occupied_cubes.h"
#include "map_builder/octomap/octomap_conversion.h"
#include "map_builder/util/errors.h"

namespace py = pybind11;
namespace mb = map_builder::core;

namespace
{
/// One build's maps, owned for Python. `map_2d` holds OccupancyGrid values (100 occupied, 0
/// free), converted in place once: the file writers read any non-zero cell as occupied.
struct PyMaps
{
  mb::BuiltMaps maps;
  std::string model_name;
};

/// A loaded model, shared between the Python object and the maps built from it.
using ModelPtr = std::shared_ptr<mb::LoadedModel>;

mb::ModelPlacement placementOf(const std::array<double, 6>& pose, double scale)
{
  mb::ModelPlacement placement;
  std::copy(pose.begin(), pose.end(), placement.pose);
  placement.scale = scale;
  return placement;
}

/// A model file, or a composed scene of (file, pose, scale) entries, loaded as the CLI loads it.
ModelPtr load(const std::vector<mb::SceneEntry>& entries, const std::vector<std::string>& exclude_models,
              const std::string& geometry_source, bool strict_world, const std::string& scene_name,
              const mb::LoadCacheSettings& cache, bool reuse_model_files, const mb::LoadWorkerSettings& worker)
{
  cache.validate();
  worker.validate();
  mb::ModelLoadOptions options;
  options.keep_parsed_model_files = reuse_model_files;
  options.exclude_models = exclude_models;
  options.geometry_source = mb::parseGeometrySource(geometry_source);
  options.strict_world = strict_world;
  std::vector<mb::SceneEntry> resolved = entries;
  for (mb::SceneEntry& entry : resolved)
    entry.file = mb::resolveModelFileName(entry.file);
  py::gil_scoped_release release;
  auto model = std::make_shared<mb::LoadedModel>(mb::loadSceneInWorker(resolved, options, scene_name, cache, worker));
  mb::releaseFreedMemory();
  return model;
}

std::shared_ptr<PyMaps> build(const ModelPtr& model, const mb::GridSpec& spec, bool fill_interior,
                              double ground_clearance, double projection_max_height, int threads,
                              std::uint64_t max_cells, std::uint64_t max_dense_cells)
{
  mb::BuildOptions options;
  options.voxelize.fill_interior = fill_interior;
  options.voxelize.threads = threads;
  options.projection.ground_clearance_m = ground_clearance;
  options.projection.max_height_m = projection_max_height;
  options.max_cells = max_cells;
  options.max_dense_cells = max_dense_cells;
  auto result = std::make_shared<PyMaps>();
  result->model_name = model->name;
  py::gil_scoped_release release;
  mb::TriangleMesh with_planes;
  result->maps = mb::buildMaps(mb::meshForGrid(*model, spec, with_planes), spec, options);
  for (std::uint8_t& cell : result->maps.map2d)
    cell = cell ? 100 : 0;
  return result;
}

/// A read-only or writable NumPy view of `count` elements at `data`, kept alive by `owner`.
template <class T>
py::array view(const T* data, std::vector<py::ssize_t> shape, py::handle owner, bool writable = false)
{
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t stride = sizeof(T);
  for (std::size_t i = shape.size(); i-- > 0;)
  {
    strides[i] = stride;
    stride *= shape[i];
  }
  py::array array(py::dtype::of<T>(), shape, strides, data, owner);
  if (!writable)
    py::detail::array_proxy(array.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return array;
}

std::vector<py::ssize_t> gridShape(const mb::GridSpec& spec)
{
  return { spec.nz(), spec.ny(), spec.nx() };
}

mb::GridSpec makeSpec(double ox, double oy, double oz, double g, int nx, int ny, int hi, int lo)
{
  auto int16 = [](const char* name, int value)
  {
    if (value < INT16_MIN || value > INT16_MAX)
      throw mb::GridSpecError(std::string(name) + " = " + std::to_string(value) + ": outside int16 (SetGrid's type)");
    return std::int16_t(value);
  };
  mb::GridSpec spec;
  spec.origin_x = ox;
  spec.origin_y = oy;
  spec.origin_z = oz;
  spec.grid_size = g;
  spec.grid_number_x = int16("grid_number_x", nx);
  spec.grid_number_y = int16("grid_number_y", ny);
  spec.grid_number_z_hi = int16("grid_number_z_hi", hi);
  spec.grid_number_z_lo = int16("grid_number_z_lo", lo);
  return spec;
}

/// The cubes of occupied_cells_vis_array (doc/contract.md section 4, Markers): per slab (one cube
/// size at one height) its level, z block coordinate, cube count, cube edge and colour, and every
/// cube centre, slab after slab, in the order the ROS 1 node writes them.
struct PyCubes
{
  std::uint64_t count = 0;
  std::uint64_t leaf_count = 0;
  unsigned min_level = 0;
  py::list slabs;
  std::vector<double> centres;  ///< count x 3
};

std::shared_ptr<PyCubes> occupiedCubes(const PyMaps& p, std::uint64_t max_cubes)
{
  auto out = std::make_shared<PyCubes>();
  std::vector<mb::OccupiedCubes::Slab> slabs;
  std::vector<std::array<float, 3>> colours;
  std::vector<double> sizes;
  {
    py::gil_scoped_release release;
    const std::pair<int, int> z_keys = mb::gridZKeys(p.maps.gridSpec());
    const mb::OccupiedCubes cubes(p.maps.octomap, max_cubes, z_keys);
    out->count = cubes.count();
    out->leaf_count = cubes.leafCount();
    out->min_level = cubes.minLevel();
    slabs = cubes.slabs();
    // Each slab's centres go to its own stretch of the array, in the payload's order within it.
    std::vector<std::size_t> cursors[mb::OCTREE_ROOT_LEVEL + 1];  // per level, z from cubes.firstZ(level)
    std::size_t offset = 0;
    for (const mb::OccupiedCubes::Slab& slab : slabs)
    {
      std::vector<std::size_t>& level_cursors = cursors[slab.level];
      if (level_cursors.empty())
        level_cursors.assign(std::size_t(cubes.zCount(slab.level)), 0);
      level_cursors[std::size_t(slab.z - cubes.firstZ(slab.level))] = offset;
      offset += 3 * slab.count;
      colours.push_back(mb::heightColor(mb::slabHeightFraction(slab, z_keys)));
      sizes.push_back(cubes.cubeSize(slab.level));
    }
    out->centres.resize(offset);
    const double resolution = cubes.resolution();
    cubes.forEach(
        [&](unsigned level, int x, int y, int z)
        {
          std::size_t& at = cursors[level][std::size_t(z - cubes.firstZ(level))];
          out->centres[at++] = mb::octreeBlockCentre(resolution, level, x);
          out->centres[at++] = mb::octreeBlockCentre(resolution, level, y);
          out->centres[at++] = mb::octreeBlockCentre(resolution, level, z);
        });
  }
  for (std::size_t i = 0; i < slabs.size(); ++i)
    out->slabs.append(py::make_tuple(slabs[i].level, slabs[i].z, slabs[i].count, sizes[i],
                                     py::make_tuple(colours[i][0], colours[i][1], colours[i][2])));
  return out;
}

/// A fit request from fit's arguments, validated (GridSpecError naming the field).
mb::GridFitRequest fitRequest(double grid_size, double margin, std::optional<double> z_min, std::optional<double> z_max,
                              std::optional<double> origin_z)
{
  mb::GridFitRequest request;
  request.grid_size = grid_size;
  request.margin_m = margin;
  request.z_min = z_min;
  request.z_max = z_max;
  request.origin_z = origin_z;
  request.validate();
  return request;
}

mb::FittedGrid fitModel(const mb::LoadedModel& model, const mb::GridFitRequest& request, double ground_clearance,
                        std::uint64_t max_cells)
{
  py::gil_scoped_release release;  // the finest-cell search fits many times over large models
  return mb::fitGrid(model, request, ground_clearance, max_cells);
}

}  // namespace

PYBIND11_MODULE(_core, m)
{
  m.doc() = "map_builder's ROS-free core: exact 3D grids, OctoMaps and 2D maps from a world's 3D model";

  // Every core error derives from MapBuilderError (a std::runtime_error): one Python class each,
  // under map_builder_py.Error, with the core's message unchanged.
  auto base = py::register_exception<mb::MapBuilderError>(m, "Error", PyExc_RuntimeError);
  py::register_exception<mb::ModelLoadError>(m, "ModelLoadError", base.ptr());
  py::register_exception<mb::GridSpecError>(m, "GridSpecError", base.ptr());
  py::register_exception<mb::ParameterError>(m, "ParameterError", base.ptr());
  py::register_exception<mb::ArchiveError>(m, "ArchiveError", base.ptr());

  py::class_<mb::GridSpec>(m, "GridSpec", "The eight SetGrid values (doc/contract.md section 1).")
      .def(py::init(&makeSpec), py::arg("origin_x"), py::arg("origin_y"), py::arg("origin_z"), py::arg("grid_size"),
           py::arg("grid_number_x"), py::arg("grid_number_y"), py::arg("grid_number_z_hi"), py::arg("grid_number_z_lo"))
      .def_readonly("origin_x", &mb::GridSpec::origin_x)
      .def_readonly("origin_y", &mb::GridSpec::origin_y)
      .def_readonly("origin_z", &mb::GridSpec::origin_z)
      .def_readonly("grid_size", &mb::GridSpec::grid_size)
      .def_readonly("grid_number_x", &mb::GridSpec::grid_number_x)
      .def_readonly("grid_number_y", &mb::GridSpec::grid_number_y)
      .def_readonly("grid_number_z_hi", &mb::GridSpec::grid_number_z_hi)
      .def_readonly("grid_number_z_lo", &mb::GridSpec::grid_number_z_lo)
      .def_property_readonly("shape", [](const mb::GridSpec& s) { return py::make_tuple(s.nz(), s.ny(), s.nx()); })
      .def_property_readonly("cell_count", &mb::GridSpec::cellCount)
      .def(
          "validate", [](const mb::GridSpec& s, std::uint64_t max_cells) { s.validate(max_cells); },
          py::arg("max_cells") = mb::DEFAULT_MAX_CELLS)
      .def("__eq__", [](const mb::GridSpec& a, const mb::GridSpec& b) { return a == b; })
      .def("__repr__", [](const mb::GridSpec& s) { return "GridSpec(" + s.toString() + ")"; })
      .def("__str__", &mb::GridSpec::toString, "The eight values as the core's messages print them.")
      .def_property_readonly("lattice_aligned", &mb::isLatticeAligned,
                             "Every cell centre is an OctoMap leaf centre (the origin is a multiple of grid_size).")
      .def("__iter__",
           [](const mb::GridSpec& s)
           {
             return py::iter(py::make_tuple(s.origin_x, s.origin_y, s.origin_z, s.grid_size, s.grid_number_x,
                                            s.grid_number_y, s.grid_number_z_hi, s.grid_number_z_lo));
           });

  py::class_<mb::LoadedModel, ModelPtr>(m, "Model", "A loaded model: map-frame triangles and the load's report.")
      .def_readonly("name", &mb::LoadedModel::name)
      .def_readonly("path", &mb::LoadedModel::path)
      .def_readonly("format", &mb::LoadedModel::format)
      .def_readonly("warnings", &mb::LoadedModel::warnings)
      .def_readonly("excluded_models", &mb::LoadedModel::excluded_models)
      .def_readonly("load_seconds", &mb::LoadedModel::load_seconds)
      .def_readonly("degenerate_triangles", &mb::LoadedModel::degenerate_triangles)
      .def_property_readonly("triangle_count", [](const mb::LoadedModel& model) { return model.mesh.size(); })
      .def_property_readonly("plane_count", [](const mb::LoadedModel& model) { return model.planes.size(); })
      .def_property_readonly("bounds",
                             [](const mb::LoadedModel& model)
                             {
                               const Eigen::AlignedBox3d box = model.mesh.bounds();
                               return py::make_tuple(py::make_tuple(box.min().x(), box.min().y(), box.min().z()),
                                                     py::make_tuple(box.max().x(), box.max().y(), box.max().z()));
                             })
      .def("summary", &mb::LoadedModel::summary)
      .def("timing_summary", &mb::LoadedModel::timingSummary)
      .def(
          "fit",
          [](const mb::LoadedModel& model, double grid_size, double margin, std::optional<double> z_min,
             std::optional<double> z_max, std::optional<double> origin_z, double ground_clearance,
             std::uint64_t max_cells) {
            return fitModel(model, fitRequest(grid_size, margin, z_min, z_max, origin_z), ground_clearance, max_cells)
                .spec;
          },
          py::arg("grid_size"), py::arg("margin") = 0.0, py::arg("z_min") = py::none(), py::arg("z_max") = py::none(),
          py::arg("origin_z") = py::none(), py::arg("ground_clearance") = 0.0,
          py::arg("max_cells") = mb::DEFAULT_MAX_CELLS,
          "The grid fit_grid would build: origin on the grid_size lattice, covering the geometry plus margin.")
      .def(
          "fit_with_summary",
          [](const mb::LoadedModel& model, double grid_size, double margin, std::optional<double> z_min,
             std::optional<double> z_max, std::optional<double> origin_z, double ground_clearance,
             std::uint64_t max_cells)
          {
            const mb::FittedGrid fit =
                fitModel(model, fitRequest(grid_size, margin, z_min, z_max, origin_z), ground_clearance, max_cells);
            return py::make_tuple(fit.spec, fit.summary());
          },
          py::arg("grid_size"), py::arg("margin") = 0.0, py::arg("z_min") = py::none(), py::arg("z_max") = py::none(),
          py::arg("origin_z") = py::none(), py::arg("ground_clearance") = 0.0,
          py::arg("max_cells") = mb::DEFAULT_MAX_CELLS,
          "As fit, with the line the fit_grid service answers (spec, cells, covered box, origin_z rule).");

  m.def(
      "check_fit_request",
      [](double grid_size, double margin, std::optional<double> z_min, std::optional<double> z_max,
         std::optional<double> origin_z) { fitRequest(grid_size, margin, z_min, z_max, origin_z); },
      py::arg("grid_size"), py::arg("margin") = 0.0, py::arg("z_min") = py::none(), py::arg("z_max") = py::none(),
      py::arg("origin_z") = py::none(),
      "Checks fit's arguments before any model is at hand; raises GridSpecError as fit would.");
  m.def("sanitize_model_name", &mb::sanitizeModelName, py::arg("name"),
        "The archive's model name: every byte outside A-Z a-z 0-9 - _ . replaced by '_' (contract section 5).");

  m.def(
      "_load",
      [](const std::vector<std::tuple<std::string, std::array<double, 6>, double>>& entries,
         const std::vector<std::string>& exclude_models, const std::string& geometry_source, bool strict_world,
         const std::string& scene_name, bool load_cache, const std::string& load_cache_dir,
         std::int64_t load_cache_max_mb, bool reuse_model_files, bool load_in_worker, std::int64_t load_memory_limit_mb,
         double load_time_limit, std::int64_t load_output_limit_mb)
      {
        std::vector<mb::SceneEntry> scene;
        for (const auto& [file, pose, scale] : entries)
          scene.push_back({ file, placementOf(pose, scale) });
        mb::LoadCacheSettings cache;
        cache.enabled = load_cache;
        cache.directory = load_cache_dir;
        cache.max_mb = load_cache_max_mb;
        mb::LoadWorkerSettings worker;
        worker.enabled = load_in_worker;
        worker.memory_limit_mb = load_memory_limit_mb;
        worker.time_limit_s = load_time_limit;
        worker.output_limit_mb = load_output_limit_mb;
        return load(scene, exclude_models, geometry_source, strict_world, scene_name, cache, reuse_model_files, worker);
      },
      py::arg("entries"), py::arg("exclude_models"), py::arg("geometry_source"), py::arg("strict_world"),
      py::arg("scene_name"), py::arg("load_cache"), py::arg("load_cache_dir"), py::arg("load_cache_max_mb"),
      py::arg("reuse_model_files"), py::arg("load_in_worker"), py::arg("load_memory_limit_mb"),
      py::arg("load_time_limit"), py::arg("load_output_limit_mb"));
  m.def(
      "default_load_cache_dir", &mb::defaultLoadCacheDirectory,
      "The load cache's folder when load_cache_dir is empty (\"\" when XDG_CACHE_HOME, ROS_HOME and HOME are unset).");
  m.def(
      "release_model_files",
      []
      {
        py::gil_scoped_release release;
        mb::releaseKeptModelFiles();
        mb::releaseFreedMemory();
      },
      "Frees the model files load() kept for later loads (reuse_model_files).");

  py::class_<PyMaps, std::shared_ptr<PyMaps>>(m, "Maps", "Every map of one grid, as set_grid publishes them.")
      .def_property_readonly("spec", [](const PyMaps& p) { return p.maps.gridSpec(); })
      .def_property_readonly("tiled", [](const PyMaps& p) { return p.maps.tiled; })
      .def_property_readonly("model_name", [](const PyMaps& p) { return p.model_name; })
      .def_property_readonly("occupied_3d", [](const PyMaps& p) { return p.maps.occupied_3d; })
      .def_property_readonly("occupied_2d", [](const PyMaps& p) { return p.maps.occupied_2d; })
      .def_property_readonly("voxelize_seconds", [](const PyMaps& p) { return p.maps.voxelize_seconds; })
      .def_property_readonly("project_seconds", [](const PyMaps& p) { return p.maps.project_seconds; })
      .def_property_readonly("octomap_seconds", [](const PyMaps& p) { return p.maps.octomap_seconds; })
      .def_property_readonly(
          "grid_3d",
          [](py::object self) -> py::object
          {
            const PyMaps& p = self.cast<const PyMaps&>();
            if (p.maps.tiled)
              return py::none();
            return view(p.maps.grid.cells().data(), gridShape(p.maps.grid.spec()), self);
          },
          "uint8 (NZ, NY, NX), 1 occupied, a read-only view of the grid (None for a tiled build)")
      .def_property_readonly(
          "map_2d",
          [](py::object self)
          {
            const PyMaps& p = self.cast<const PyMaps&>();
            const mb::GridSpec& s = p.maps.gridSpec();
            return view(reinterpret_cast<const std::int8_t*>(p.maps.map2d.data()), { s.ny(), s.nx() }, self);
          },
          "int8 (NY, NX) in OccupancyGrid order and values (100 occupied, 0 free), a read-only view")
      .def_property_readonly(
          "octomap_binary",
          [](py::object self)
          {
            const PyMaps& p = self.cast<const PyMaps&>();
            return view(p.maps.octomap.binary.data(), { py::ssize_t(p.maps.octomap.binary.size()) }, self);
          },
          "int8: octomap_msgs/Octomap.data of octomap_binary (OcTree::writeBinaryData), a read-only view")
      .def_property_readonly(
          "octomap_full",
          [](py::object self)
          {
            const PyMaps& p = self.cast<const PyMaps&>();
            return view(p.maps.octomap.full.data(), { py::ssize_t(p.maps.octomap.full.size()) }, self);
          },
          "int8: octomap_msgs/Octomap.data of octomap_full (OcTree::writeData), a read-only view")
      .def_property_readonly("octomap_resolution", [](const PyMaps& p) { return p.maps.octomap.resolution; })
      .def("occupied_cubes", &occupiedCubes, py::arg("max_cubes") = 500000,
           "The cubes of occupied_cells_vis_array: the occupied OctoMap leaves, merged to at most max_cubes.")
      .def(
          "write",
          [](const PyMaps& p, const std::string& directory, const std::string& basename)
          {
            mb::validateMapBasename(basename);
            py::gil_scoped_release release;
            return mb::writeAllMapFiles(directory, basename, p.maps);
          },
          py::arg("directory"), py::arg("basename"),
          "Writes the files map_builder_cli writes (.pgm .yaml .bt .ot .binvox .png); returns their paths.");

  py::class_<PyCubes, std::shared_ptr<PyCubes>>(
      m, "OccupiedCubes", "The cubes of occupied_cells_vis_array (doc/contract.md section 4, Markers).")
      .def_readonly("count", &PyCubes::count)
      .def_readonly("leaf_count", &PyCubes::leaf_count, "occupied leaves (the cube count before merging)")
      .def_readonly("min_level", &PyCubes::min_level, "> 0 when leaves were merged into 2^min_level-cell cubes")
      .def_readonly("slabs", &PyCubes::slabs,
                    "(level, z, count, cube_size, (r, g, b)) per CUBE_LIST marker, by level then z")
      .def_property_readonly(
          "centres",
          [](py::object self)
          {
            const PyCubes& c = self.cast<const PyCubes&>();
            return view(c.centres.data(), { py::ssize_t(c.centres.size() / 3), 3 }, self);
          },
          "float64 (count, 3): the cube centres, slab after slab, a read-only view");

  m.def("_build", &build, py::arg("model"), py::arg("spec"), py::arg("fill_interior"), py::arg("ground_clearance"),
        py::arg("projection_max_height"), py::arg("threads"), py::arg("max_cells"), py::arg("max_dense_cells"));

  m.attr("DEFAULT_MAX_CELLS") = mb::DEFAULT_MAX_CELLS;
  m.attr("DEFAULT_MAX_DENSE_CELLS") = mb::DEFAULT_MAX_DENSE_CELLS;
  m.attr("DEFAULT_LOAD_CACHE_MAX_MB") = mb::DEFAULT_LOAD_CACHE_MAX_MB;
  m.attr("DEFAULT_LOAD_MEMORY_LIMIT_MB") = mb::DEFAULT_LOAD_MEMORY_LIMIT_MB;
  m.attr("DEFAULT_LOAD_TIME_LIMIT") = mb::DEFAULT_LOAD_TIME_LIMIT;
  m.attr("DEFAULT_LOAD_OUTPUT_LIMIT_MB") = mb::DEFAULT_LOAD_OUTPUT_LIMIT_MB;

  py::class_<mb::ProbabilityArchive, std::shared_ptr<mb::ProbabilityArchive>>(
      m, "Archive", "One .map probability archive (doc/contract.md section 5).")
      .def_readonly("model_name", &mb::ProbabilityArchive::model_name)
      .def_readonly("spec", &mb::ProbabilityArchive::spec)
      .def_property_readonly(
          "time", [](const mb::ProbabilityArchive& a)
          { return py::make_tuple(a.time.year, a.time.month, a.time.day, a.time.hour, a.time.minute, a.time.second); })
      .def_property_readonly(
          "probability",
          [](py::object self)
          {
            const auto& a = self.cast<const mb::ProbabilityArchive&>();
            return view(a.probability.data(), gridShape(a.spec), self);
          },
          "float64 (NZ, NY, NX), a read-only view");

  m.def(
      "read_archive",
      [](const std::string& path)
      {
        py::gil_scoped_release release;
        return std::make_shared<mb::ProbabilityArchive>(mb::readArchive(path));
      },
      py::arg("path"), "Reads and validates a .map file; raises ArchiveError naming the first fault.");
  m.def(
      "write_archive",
      [](const std::string& directory, const std::string& model_name, const mb::GridSpec& spec,
         py::array_t<double, py::array::c_style | py::array::forcecast> probability)
      {
        mb::ProbabilityArchive archive;
        archive.model_name = model_name;
        archive.time = mb::archiveTimeNow();
        archive.spec = spec;
        archive.probability.assign(probability.data(), probability.data() + probability.size());
        py::gil_scoped_release release;
        return mb::writeArchive(directory, archive);
      },
      py::arg("directory"), py::arg("model_name"), py::arg("spec"), py::arg("probability"),
      "Writes a new <model>_<date>_<time>.map in directory (never overwriting); returns its path.");
}
