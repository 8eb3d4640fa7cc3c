// Mesh files through assimp: how their axes and units become map coordinates (readMeshScene(),
// the one place for it), the whole file, and its parts as Gazebo names them (SDF <submesh>).

#include <assimp/DefaultIOSystem.h>
#include <assimp/MemoryIOWrapper.h>
#include <assimp/commonMetaData.h>
#include <assimp/config.h>
#include <assimp/importerdesc.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cstdint>
#include <cstring>
#include <exception>
#include <fstream>
#include <iterator>
#include <new>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "loaders/internal/load_inputs.h"
#include "loaders/internal/loaders_internal.h"
#include "loaders/mesh/internal/collada_checks.h"
#include "loaders/mesh/internal/collada_leniency.h"
#include "loaders/mesh/internal/mesh_file_checks.h"
#include "map_builder/util/text.h"

namespace map_builder::core
{
namespace detail
{
namespace
{
/// assimp's name for a COLLADA node without a `name` attribute when it is told to keep COLLADA names.
const char* const COLLADA_AUTO_NAME = "$ColladaAutoName$_";

std::string lowerExtension(const std::string& path)
{
  const std::size_t slash = path.find_last_of('/');
  const std::size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash))
  {
    return "";
  }
  return toLower(path.substr(dot + 1));
}

bool isCollada(const std::string& ext)
{
  return ext == "dae" || ext == "zae";
}

bool isGltf(const std::string& ext)
{
  return ext == "gltf" || ext == "glb";
}

Eigen::Affine3d toEigen(const aiMatrix4x4& m)
{
  Eigen::Matrix4d matrix;
  matrix << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4;
  return Eigen::Affine3d(matrix);
}

/// The text of `path` when it is COLLADA (a .dae, or a file that says <COLLADA early on), else "".
std::string colladaText(const std::string& path, const std::string& ext)
{
  std::ifstream file(path, std::ios::binary);
  if (ext != "dae")
  {
    // Only the head decides, so an STL or PLY of any size is not read a second time here.
    std::string head(4096, '\0');
    file.read(&head[0], std::streamsize(head.size()));
    head.resize(std::size_t(file.gcount()));
    if (toLower(head).find("<collada") == std::string::npos)
      return "";
    file.clear();
    file.seekg(0);
  }
  return std::string((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
}

/**
 * assimp's file system with two additions: every file an importer opens is recorded for the load
 * cache (a glTF's .bin buffers, an OBJ's .mtl, ...), and one file may be served from memory (a
 * COLLADA file relaxed by relaxColladaForAssimp()) while assimp still sees the real path, so that
 * its extension picks the importer and relative references resolve from the real folder.
 */
class RecordingIOSystem : public Assimp::DefaultIOSystem
{
public:
  RecordingIOSystem() = default;
  RecordingIOSystem(std::string path, std::string bytes) : path_(std::move(path)), bytes_(std::move(bytes)) {}
  bool Exists(const char* file) const override
  {
    // DefaultIOSystem::Exists() opens the file (fopen): a FIFO or a device there would block it.
    return (!path_.empty() && path_ == file) || (notARegularFile(file).empty() && DefaultIOSystem::Exists(file));
  }
  Assimp::IOStream* Open(const char* file, const char* mode = "rb") override
  {
    const bool reading = std::strchr(mode, 'w') == nullptr && std::strchr(mode, 'a') == nullptr;
    if (reading)
      recordFileRead(file);
    if (reading && !path_.empty() && path_ == file)
      return new Assimp::MemoryIOStream(reinterpret_cast<const std::uint8_t*>(bytes_.data()), bytes_.size(), false);
    // A file the mesh names (an OBJ's mtllib, a glTF buffer) that is a FIFO or a device would be
    // read forever: it is one assimp cannot open, as a missing one.
    if (reading && !notARegularFile(file).empty())
      return nullptr;
    return DefaultIOSystem::Open(file, mode);
  }
  void Close(Assimp::IOStream* stream) override { delete stream; }

private:
  std::string path_, bytes_;
};

/// The importer that read the scene as it names itself, else the one registered for the extension.
std::string importerName(const Assimp::Importer& importer, const aiScene& scene, const std::string& ext)
{
  aiString name;
  if (scene.mMetaData != nullptr && scene.mMetaData->Get(AI_METADATA_SOURCE_FORMAT, name) && name.length > 0)
  {
    return name.C_Str();
  }
  const std::size_t index = importer.GetImporterIndex(ext.c_str());
  const aiImporterDesc* desc = index == static_cast<std::size_t>(-1) ? nullptr : importer.GetImporterInfo(index);
  return desc != nullptr && desc->mName != nullptr ? desc->mName : "unknown importer";
}

/**
 * Every face index of every mesh of `scene` names one of its mesh's vertices, and every node's mesh
 * one of the scene's meshes. aiProcess_ValidateDataStructure checks these too, but an importer
 * that skips it (or a validation that lets one through) must not make map_builder read outside
 * an array: the file is refused, naming the mesh, not skipped.
 */
void checkSceneIndices(const std::string& path, const aiScene& scene)
{
  for (unsigned int m = 0; m < scene.mNumMeshes; ++m)
  {
    const aiMesh* mesh = scene.mMeshes == nullptr ? nullptr : scene.mMeshes[m];
    const std::string name = "mesh " + std::to_string(m) +
                             (mesh != nullptr && mesh->mName.length > 0 ? " " + quoted(mesh->mName.C_Str()) : "");
    if (mesh == nullptr)
      throw modelLoadError(path, "assimp returned no data for " + name);
    if ((mesh->mNumVertices > 0 && mesh->mVertices == nullptr) || (mesh->mNumFaces > 0 && mesh->mFaces == nullptr))
      throw modelLoadError(path, "assimp returned " + name + " without its vertex or face array");
    for (unsigned int f = 0; f < mesh->mNumFaces; ++f)
    {
      const aiFace& face = mesh->mFaces[f];
      for (unsigned int i = 0; i < face.mNumIndices; ++i)
        if (face.mIndices == nullptr || face.mIndices[i] >= mesh->mNumVertices)
          throw modelLoadError(
              path, name + " face " + std::to_string(f) + " has the vertex index " +
                        (face.mIndices == nullptr ? std::string("(none)") : std::to_string(face.mIndices[i])) +
                        ", but the mesh has " + std::to_string(mesh->mNumVertices) + " vertices");
    }
  }
  std::vector<const aiNode*> todo{ scene.mRootNode };
  while (!todo.empty())
  {
    const aiNode* node = todo.back();
    todo.pop_back();
    for (unsigned int n = 0; n < node->mNumMeshes; ++n)
      if (node->mMeshes[n] >= scene.mNumMeshes)
        throw modelLoadError(path, "node " + quoted(node->mName.C_Str()) + " refers to mesh " +
                                       std::to_string(node->mMeshes[n]) + ", but the file has " +
                                       std::to_string(scene.mNumMeshes) + " meshes");
    for (unsigned int c = 0; c < node->mNumChildren; ++c)
      if (node->mChildren[c] != nullptr)
        todo.push_back(node->mChildren[c]);
  }
}

/// A mesh file read by assimp, and the transform from its scene's root frame to map axes.
struct MeshScene
{
  Assimp::Importer importer;
  const aiScene* scene = nullptr;
  Eigen::Affine3d to_map = Eigen::Affine3d::Identity();
  std::string format;
};

/**
 * Reads `path` with the one convention every mesh path uses (map_model, map_models, SDF meshes
 * and SDF submeshes), so a file means what the ROS tools make of it:
 *
 * - COLLADA (.dae, .zae): the vertices as written, through every node transform, scaled by
 *   `<unit meter>`; `<up_axis>` is ignored. Gazebo classic loads it so
 *   (gazebo/common/ColladaLoader.cc: Load() applies only `<unit meter>`, LoadNode() the node
 *   transforms), and so do rviz (src/rviz/mesh_loader.cpp: buildMesh() skips assimp's root
 *   transform, which holds its up-axis turn, and getMeshUnitRescale() applies `<unit>`) and
 *   MoveIt's collision meshes (geometric_shapes src/mesh_operations.cpp resets the root transform
 *   for the same reason). assimp 5.2 would turn Z_UP and X_UP files Y-up through its root node,
 *   which is the `<visual_scene>` itself, never an authored node;
 *   AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION leaves that root with the `<unit>` scale only, so
 *   walking every node transform from the root gives Gazebo's vertices. COLLADA names are kept
 *   (AI_CONFIG_IMPORT_COLLADA_USE_COLLADA_NAMES) for colladaParts().
 * - glTF (.gltf, .glb): Y up by its specification, turned Z up by +90 deg about x,
 *   (x, y, z) -> (x, -z, y), as ROS 2's rviz does.
 * - Everything else (OBJ, STL, PLY, ...): as written, metres and Z up, as Gazebo's and rviz's loaders.
 *
 * No aiProcess_FindDegenerates: zero-area triangles still touch cells and are kept.
 *
 * Before assimp reads a file, the sizes it declares are checked against its bytes
 * (mesh_file_checks.h, collada_checks.h), so that a hostile file is refused instead of exhausting
 * memory or the stack; after, every face index is checked against its mesh's vertices. assimp's
 * skeleton meshes are off (AI_CONFIG_IMPORT_NO_SKELETON_MESHES): for a file with nodes or bones
 * but no mesh, assimp would otherwise make up pyramids along the node hierarchy, geometry the file
 * does not hold. Gazebo classic's own ColladaLoader reads no geometry from such a file; rviz
 * (src/rviz/mesh_loader.cpp, which leaves the option unset) would draw the pyramids, and the map
 * follows Gazebo. assimp's MD5 importer ignores the option for an .md5anim without its mesh, so
 * such a scene (its root is "<MD5_Hierarchy>") is refused as one without geometry.
 */
void readMeshScene(const std::string& path, MeshScene& mesh)
{
  requireRegularFile(path);
  const std::string ext = lowerExtension(path);
  const MeshFileSizes sizes = checkMeshFileSizes(path, ext);
  const std::string collada = colladaText(path, ext);
  std::string served;
  bool serve = false;
  if (!collada.empty())
  {
    const std::vector<Token> tokens = tokenize(collada);
    checkColladaDocument(path, collada, tokens);
    // Text Gazebo 11's ColladaLoader reads and assimp refuses, none of it geometry
    // (collada_leniency.h); a file that needs no rewrite is read by assimp itself, untouched.
    std::vector<ColladaRelaxation> applied;
    serve = relaxColladaForAssimp(collada, tokens, served, applied);
  }
  else if (sizes.truncate)
  {
    // A binary STL with bytes after its last triangle: assimp is given its triangles only.
    std::ifstream file(path, std::ios::binary);
    served.resize(sizes.serve_bytes);
    file.read(&served[0], std::streamsize(served.size()));
    served.resize(std::size_t(file.gcount()));
    serve = true;
  }
  recordFileRead(path);
  // The importer owns its IO system.
  mesh.importer.SetIOHandler(serve ? new RecordingIOSystem(path, std::move(served)) : new RecordingIOSystem());
  mesh.importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  mesh.importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_USE_COLLADA_NAMES, true);
  mesh.importer.SetPropertyBool(AI_CONFIG_IMPORT_NO_SKELETON_MESHES, true);
  try
  {
    mesh.scene = mesh.importer.ReadFile(path, aiProcess_Triangulate | aiProcess_ValidateDataStructure);
  }
  catch (const std::bad_alloc&)
  {
    throw modelLoadError(path, outOfMemory());
  }
  catch (const std::exception& e)
  {
    throw modelLoadError(path, std::string("assimp failed: ") + e.what());
  }
  catch (...)
  {
    throw modelLoadError(path, "assimp failed with an exception that is not a std::exception");
  }
  if (mesh.scene == nullptr)
  {
    // Importer::ReadFile() catches every std::exception itself and keeps only its what().
    const std::string error = mesh.importer.GetErrorString();
    if (error == std::bad_alloc().what() || error == std::bad_array_new_length().what())
      throw modelLoadError(path, outOfMemory());
    throw modelLoadError(path, "assimp cannot read it: " + error);
  }
  if (mesh.scene->mRootNode == nullptr)
    throw modelLoadError(path, "assimp read no scene graph (no root node)");
  if (std::strcmp(mesh.scene->mRootNode->mName.C_Str(), "<MD5_Hierarchy>") == 0)
    throw modelLoadError(path,
                         "it contains no geometry: an MD5 animation without its mesh (assimp would draw its "
                         "skeleton as made-up pyramids)");
  checkSceneIndices(path, *mesh.scene);
  mesh.format = "assimp: " + importerName(mesh.importer, *mesh.scene, ext);
  if (isGltf(ext))
  {
    Eigen::Matrix3d y_up_to_z_up;
    y_up_to_z_up << 1, 0, 0, 0, 0, -1, 0, 1, 0;
    mesh.to_map.linear() = y_up_to_z_up;
  }
}

/**
 * COLLADA parts as Gazebo classic's ColladaLoader names its submeshes (ColladaLoader.cc:
 * LoadNode(), LoadTriangles(), LoadPolylist()): every primitive group of a node's geometry is a
 * submesh named after the `name` attribute of the node LoadNode() entered last. LoadNode()
 * records a node's name, then loads its child nodes, and only then its own geometry, so a
 * node's geometry takes the name of its last named descendant, and a node without a `name` the
 * name of the node loaded before it; ids never count. Gazebo's Mesh::GetSubMesh() returns the
 * first submesh of a name, so parts are listed in that loading order and each has one name.
 * assimp names nodes after the `name` attribute, nameless ones COLLADA_AUTO_NAME<n>; its root is
 * the `<visual_scene>`, which Gazebo does not name. Known differences, both rare in model files:
 * within one geometry Gazebo loads all `<triangles>` groups before the `<polylist>` ones where
 * assimp keeps the file's order, so "first" can differ when a geometry mixes both; and assimp
 * also loads the geometry of a node that has an `<instance_node>`, and every instance, where
 * Gazebo loads only the first instance.
 */
void colladaParts(const aiScene& scene, const aiNode& node, const Eigen::Affine3d& parent, std::string& current,
                  std::vector<MeshPart>& parts)
{
  const Eigen::Affine3d world = parent * toEigen(node.mTransformation);
  const std::string name = node.mName.C_Str();
  if (&node != scene.mRootNode &&
      name.compare(0, std::char_traits<char>::length(COLLADA_AUTO_NAME), COLLADA_AUTO_NAME) != 0)
    current = name;
  for (unsigned int c = 0; c < node.mNumChildren; ++c)
    colladaParts(scene, *node.mChildren[c], world, current, parts);
  for (unsigned int n = 0; n < node.mNumMeshes; ++n)
  {
    MeshPart part;
    part.names = { current };
    appendAssimpMesh(*scene.mMeshes[node.mMeshes[n]], world, part.triangles);
    parts.push_back(std::move(part));
  }
}

/**
 * Parts of any other format: one per assimp mesh, named after the mesh and after its node and
 * every node above it (an OBJ object `o part_a` is a node of that name with one mesh per material).
 */
void otherParts(const aiScene& scene, const aiNode& node, const Eigen::Affine3d& parent,
                std::vector<std::string>& node_names, std::vector<MeshPart>& parts)
{
  const Eigen::Affine3d world = parent * toEigen(node.mTransformation);
  if (node.mName.length > 0)
    node_names.push_back(node.mName.C_Str());
  for (unsigned int n = 0; n < node.mNumMeshes; ++n)
  {
    const aiMesh& mesh = *scene.mMeshes[node.mMeshes[n]];
    MeshPart part;
    part.names = node_names;
    if (mesh.mName.length > 0)
      part.names.push_back(mesh.mName.C_Str());
    appendAssimpMesh(mesh, world, part.triangles);
    parts.push_back(std::move(part));
  }
  for (unsigned int c = 0; c < node.mNumChildren; ++c)
    otherParts(scene, *node.mChildren[c], world, node_names, parts);
  if (node.mName.length > 0)
    node_names.pop_back();
}

}  // namespace

void appendAssimpMesh(const aiMesh& part, const Eigen::Affine3d& world, TriangleMesh& mesh)
{
  for (unsigned int f = 0; f < part.mNumFaces; ++f)
  {
    const aiFace& face = part.mFaces[f];
    // After aiProcess_Triangulate only points and lines have another index count: no surface.
    if (face.mNumIndices != 3)
      continue;
    Triangle triangle;
    for (int v = 0; v < 3; ++v)
    {
      const aiVector3D& p = part.mVertices[face.mIndices[v]];
      triangle[v] = world * Eigen::Vector3d(p.x, p.y, p.z);
    }
    mesh.triangles.push_back(triangle);
  }
}

MeshParts loadMeshParts(const std::string& path)
{
  MeshScene mesh;
  readMeshScene(path, mesh);
  MeshParts result;
  result.format = mesh.format;
  result.first_match_only = isCollada(lowerExtension(path));
  if (result.first_match_only)
  {
    std::string current;
    colladaParts(*mesh.scene, *mesh.scene->mRootNode, mesh.to_map, current, result.parts);
  }
  else
  {
    std::vector<std::string> node_names;
    otherParts(*mesh.scene, *mesh.scene->mRootNode, mesh.to_map, node_names, result.parts);
  }
  return result;
}

TriangleMesh MeshParts::all() const
{
  TriangleMesh mesh;
  std::size_t count = 0;
  for (const MeshPart& part : parts)
    count += part.triangles.size();
  mesh.triangles.reserve(count);
  for (const MeshPart& part : parts)
    mesh.append(part.triangles);
  return mesh;
}

TriangleMesh MeshParts::submesh(const std::string& path, const std::string& name, bool center) const
{
  TriangleMesh triangles;
  std::set<std::string> names;
  for (const MeshPart& part : parts)
  {
    names.insert(part.names.begin(), part.names.end());
    if (std::find(part.names.begin(), part.names.end(), name) == part.names.end())
      continue;
    triangles.append(part.triangles);
    if (first_match_only)
      break;
  }
  if (triangles.empty())
  {
    std::string available;
    for (const std::string& n : names)
      if (!n.empty())
        available += (available.empty() ? "'" : ", '") + n + "'";
    throw modelLoadError(path, "it has no submesh '" + name +
                                   "' with triangles (names: " + (available.empty() ? "none" : available) + ")");
  }
  if (center)
  {
    Eigen::Affine3d shift = Eigen::Affine3d::Identity();
    shift.translation() = -triangles.bounds().center();
    triangles.transform(shift);
  }
  return triangles;
}

TriangleMesh loadWithAssimp(const std::string& path, std::string& format)
{
  const MeshParts parts = loadMeshParts(path);
  format = parts.format;
  return parts.all();
}

}  // namespace detail
}  // namespace map_builder::core
