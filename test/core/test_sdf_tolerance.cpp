// SDF tolerance: what sdformat 12 refuses and Gazebo 11 loads is mapped with a warning naming the
// file, model and link; what leaves geometry unknown still stops the load with a clear message.
// Fixtures: test/data/sdf/tolerance/ (each states its geometry in its header comment) and small
// worlds written here. Expected bounds and counts are worked out from the boxes' sizes and poses.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <string>
#include <vector>

#include "loaders/gazebo/internal/sdf_tolerance.h"
#include "loaders/gazebo/internal/xml_text.h"
#include "map_builder/loaders/model_loader.h"
#include "map_builder/util/errors.h"
#include "sdf_test_helpers.h"

namespace map_builder::core
{
namespace
{
using test::boxModel;
using test::SdfFiles;

std::string toleranceData(const std::string& name)
{
  return std::string(MAP_BUILDER_SOURCE_DIR) + "/test/data/sdf/tolerance/" + name;
}

/// The warnings that contain every fragment.
std::vector<std::string> warningsWith(const LoadedModel& model, std::initializer_list<std::string> fragments)
{
  std::vector<std::string> found;
  for (const std::string& warning : model.warnings)
    if (std::all_of(fragments.begin(), fragments.end(),
                    [&warning](const std::string& f) { return warning.find(f) != std::string::npos; }))
      found.push_back(warning);
  return found;
}

std::string allWarnings(const LoadedModel& model)
{
  std::string text;
  for (const std::string& warning : model.warnings)
    text += warning + "\n";
  return text;
}

void expectBounds(const TriangleMesh& mesh, const Eigen::Vector3d& min, const Eigen::Vector3d& max)
{
  ASSERT_FALSE(mesh.empty());
  EXPECT_TRUE(mesh.bounds().min().isApprox(min, 1e-9)) << mesh.bounds().min().transpose();
  EXPECT_TRUE(mesh.bounds().max().isApprox(max, 1e-9)) << mesh.bounds().max().transpose();
}

/// A model of one box link, `extra` inside the model element.
std::string modelWith(const std::string& name, const std::string& extra, const std::string& link = "link")
{
  return "<model name=\"" + name + "\"><link name=\"" + link +
         "\"><collision name=\"c\"><geometry><box><size>1 1 1</size></box></geometry></collision></link>" + extra +
         "</model>\n";
}

// ------------------------------------------------------------------------ tolerated faults

TEST(SdfTolerance, InvalidInertiaLoadsWithAWarningNamingFileModelAndLink)
{
  // The 2 x 1 x 0.5 box centred at (1, 2, 0.25) of the fixture's header comment.
  const std::string path = toleranceData("invalid_inertia.world");
  const LoadedModel model = loadModel(path);
  EXPECT_EQ(model.mesh.size(), 12u);
  expectBounds(model.mesh, { 0, 1.5, 0 }, { 2, 2.5, 0.5 });
  const auto warnings =
      warningsWith(model, { path + ": line 13:", "model 'cart' link 'chassis'", "invalid inertia", "tolerated" });
  EXPECT_EQ(warnings.size(), 1u) << allWarnings(model);
  EXPECT_EQ(model.warnings.size(), 1u) << allWarnings(model);
}

TEST(SdfTolerance, ValuesOutOfSdformatsRangesOutsideGeometryAreLeftOut)
{
  // Two 1 m boxes at x = 0 and x = 3; <mu> -1 twice (lines 20 and 32), <mu2> -1 (21), <near> -1 (41).
  const std::string path = toleranceData("friction.world");
  const LoadedModel model = loadModel(path);
  EXPECT_EQ(model.mesh.size(), 24u);
  expectBounds(model.mesh, { -0.5, -0.5, 0 }, { 3.5, 0.5, 1 });
  EXPECT_EQ(warningsWith(model, { path + ": line 20:", "collision 'first'", "<mu>", "minimum allowed value of [0]",
                                  "1 more <mu>" })
                .size(),
            1u)
      << allWarnings(model);
  EXPECT_EQ(warningsWith(model, { path + ": line 21:", "<mu2>" }).size(), 1u) << allWarnings(model);
  EXPECT_EQ(warningsWith(model, { path + ": line 41:", "sensor 'camera'", "<near>" }).size(), 1u) << allWarnings(model);
  EXPECT_EQ(model.warnings.size(), 3u) << allWarnings(model);
}

TEST_F(SdfFiles, UnreadableValuesOutsideGeometryAreLeftOut)
{
  // A friction coefficient that is no number at all, on a 1 m box at (0, 0, 0.5).
  const std::string path =
      writeWorld("w.world",
                 "<model name=\"m\"><static>true</static><link name=\"l\"><collision name=\"c\"><pose>0 0 0.5 0 0 0"
                 "</pose><geometry><box><size>1 1 1</size></box></geometry>\n<surface><friction><ode><mu>slippery</mu>"
                 "</ode></friction></surface></collision></link></model>");
  const LoadedModel model = loadModel(path);
  expectBounds(model.mesh, { -0.5, -0.5, 0 }, { 0.5, 0.5, 1 });
  EXPECT_EQ(warningsWith(model, { path + ": line 5:", "<mu>", "slippery", "left out" }).size(), 1u)
      << allWarnings(model);
}

TEST_F(SdfFiles, TinyXmlLeniencyInTheWorldAndInIncludedModelFiles)
{
  // lenient.world: its declaration after a licence comment and an unquoted name; it includes
  // licence_first (declaration after a comment, a mesh relative to the model file), which includes
  // unquoted_names (unquoted names). The boxes of the fixture's comment: 36 triangles.
  const std::string path = toleranceData("lenient.world");
  const LoadedModel model = loadModel(path);
  EXPECT_EQ(model.mesh.size(), 36u);
  expectBounds(model.mesh, { -5.1, -2, 0 }, { 11, 2, 3 });
  EXPECT_EQ(warningsWith(model,
                         { path, "line 6: XML declaration", "line 16: unquoted attribute value name=walls", "TinyXML" })
                .size(),
            1u)
      << allWarnings(model);
  EXPECT_EQ(warningsWith(model, { toleranceData("licence_first/model.sdf"), "line 5: XML declaration" }).size(), 1u)
      << allWarnings(model);
  EXPECT_EQ(warningsWith(model, { toleranceData("unquoted_names/model.sdf"),
                                  "line 4: unquoted attribute value "
                                  "name=crate" })
                .size(),
            1u)
      << allWarnings(model);
  EXPECT_EQ(model.warnings.size(), 3u) << allWarnings(model);

  // The unquoted names are the names: model 'crate' (12 triangles) leaves with exclude_models.
  ModelLoadOptions options;
  options.exclude_models = { "licence_first::crate", "walls" };
  const LoadedModel without = loadModel(path, ModelPlacement(), options);
  EXPECT_EQ(without.mesh.size(), 12u);
  expectBounds(without.mesh, { 10, 0, 0 }, { 11, 1, 2 });
}

TEST_F(SdfFiles, RepairedCopiesKeepLineNumbers)
{
  // An unquoted attribute on line 3 and <mu> -1 on line 6 are tolerated; the box size on line 9
  // is not, and its error still names line 9 of this file.
  const std::string path = write("w.world",
                                 "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\"><world name=\"w\">\n"
                                 "<model name=m><static>true</static><link name=\"l\">\n"
                                 "<collision name=\"a\"><geometry><box><size>1 1 1</size></box>\n"
                                 "</geometry><surface><friction><ode>\n<mu>-1</mu>\n"
                                 "</ode></friction></surface></collision>\n<collision name=\"b\">\n"
                                 "<geometry><box><size>1 x 1</size></box></geometry>\n"
                                 "</collision></link></model></world></sdf>\n");
  expectError(path, { "not valid", "line 9", "<size>" });
}

TEST_F(SdfFiles, DuplicateNamesAreAllMappedAsGazeboLoadsThem)
{
  // Two models 'crate' (x = 0 and x = 5) and a link with two collisions 'c' (y = 0 and y = 3):
  // sdformat keeps only the first of each; Gazebo 11 simulates all. 4 boxes, 48 triangles.
  const std::string path = writeWorld(
      "w.world", boxModel("crate", "0 0 0.5 0 0 0", "1 1 1") + boxModel("crate", "5 0 0.5 0 0 0", "1 1 1") +
                     "<model name=\"shelf\"><static>true</static><pose>0 10 0 0 0 0</pose><link name=\"l\">"
                     "<collision name=\"c\"><pose>0 0 0.5 0 0 0</pose><geometry><box><size>1 1 1</size></box>"
                     "</geometry></collision><collision name=\"c\"><pose>0 3 0.5 0 0 0</pose><geometry><box><size>"
                     "1 1 1</size></box></geometry></collision></link></model>");
  const LoadedModel model = loadModel(path);
  EXPECT_EQ(model.mesh.size(), 48u);
  expectBounds(model.mesh, { -0.5, -0.5, 0 }, { 5.5, 13.5, 1 });
  EXPECT_FALSE(warningsWith(model, { path, "crate", "already exists", "tolerated" }).empty()) << allWarnings(model);
  EXPECT_FALSE(warningsWith(model, { "collision with name[c] already exists" }).empty()) << allWarnings(model);
}

TEST_F(SdfFiles, JointFaultsAndReservedNamesAreWarningsAndPosesStillResolve)
{
  // SDF 1.7: link 'b' is placed relative_to link 'a' (1, 0, 0) by (0, 2, 0): at (1, 2, 0). The
  // joint's child is no frame of the model and a second joint is named 'world' (reserved).
  // The frame graph still resolves 'b' through 'a': boxes about (1, 0, 0) and (1, 2, 0).
  const std::string path = writeWorld(
      "w.world",
      "<model name=\"arm\"><static>true</static>"
      "<link name=\"a\"><pose>1 0 0 0 0 0</pose><collision name=\"c\"><geometry><box><size>1 1 1</size></box>"
      "</geometry></collision></link>"
      "<link name=\"b\"><pose relative_to=\"a\">0 2 0 0 0 0</pose><collision name=\"c\"><geometry><box><size>1 1 1"
      "</size></box></geometry></collision></link>"
      "<joint name=\"hinge\" type=\"revolute\"><parent>a</parent><child>no_such_link</child><axis><xyz>0 0 1</xyz>"
      "</axis></joint>"
      "<joint name=\"world\" type=\"fixed\"><parent>world</parent><child>a</child></joint></model>",
      "1.7");
  const LoadedModel model = loadModel(path);
  EXPECT_EQ(model.mesh.size(), 24u);
  expectBounds(model.mesh, { 0.5, -0.5, -0.5 }, { 1.5, 2.5, 0.5 });
  EXPECT_FALSE(warningsWith(model, { "no_such_link", "tolerated" }).empty()) << allWarnings(model);
  EXPECT_FALSE(warningsWith(model, { "model 'arm' joint 'world'", "reserved", "tolerated" }).empty())
      << allWarnings(model);
}

TEST_F(SdfFiles, PoseTheGraphCannotResolveIsTakenRelativeToItsParent)
{
  // Link 'b' is placed relative_to a frame that does not exist: sdformat's graph cannot resolve
  // it, so its <pose> (0, 2, 0) is taken relative to the model at (5, 0, 0), as Gazebo 11 places
  // links of SDF before 1.7: the box about (5, 2, 0). Link 'a' resolves normally, about (5, 0, 0).
  const std::string path = writeWorld(
      "w.world",
      "<model name=\"m\"><static>true</static><pose>5 0 0 0 0 0</pose>"
      "<link name=\"a\"><collision name=\"c\"><geometry><box><size>1 1 1</size></box></geometry></collision></link>"
      "<link name=\"b\"><pose relative_to=\"nowhere\">0 2 0 0 0 0</pose><collision name=\"c\"><geometry><box><size>"
      "1 1 1</size></box></geometry></collision></link></model>",
      "1.7");
  const LoadedModel model = loadModel(path);
  ASSERT_EQ(model.mesh.size(), 24u);
  TriangleMesh b;
  b.triangles.assign(model.mesh.triangles.begin() + 12, model.mesh.triangles.end());
  expectBounds(b, { 4.5, 1.5, -0.5 }, { 5.5, 2.5, 0.5 });
  EXPECT_FALSE(warningsWith(model, { "nowhere", "tolerated" }).empty()) << allWarnings(model);
  EXPECT_FALSE(warningsWith(model, { "model 'm' link 'b'", "cannot be resolved through the frame graph" }).empty())
      << allWarnings(model);
}

TEST_F(SdfFiles, MaterialsWithoutUriAndModelsWithoutLinksAreWarnings)
{
  // A visual whose material <script> has no <uri>, and a non-static model with no link; the box
  // of model 'm' (1 m, at the origin) is the map.
  const std::string path =
      writeWorld("w.world",
                 "<model name=\"m\"><static>true</static><link name=\"l\"><collision name=\"c\"><geometry><box><size>"
                 "1 1 1</size></box></geometry></collision><visual name=\"v\"><geometry><box><size>1 1 1</size></box>"
                 "</geometry><material><script><name>Gazebo/Grey</name></script></material></visual></link></model>"
                 "<model name=\"empty\"><pose>3 0 0 0 0 0</pose></model>");
  const LoadedModel model = loadModel(path);
  EXPECT_EQ(model.mesh.size(), 12u);
  EXPECT_EQ(warningsWith(model, { path + ": line 4: model 'm' link 'l' visual 'v'", "<script>", "<uri>" }).size(), 1u)
      << allWarnings(model);
  EXPECT_FALSE(warningsWith(model, { "at least one link", "tolerated" }).empty()) << allWarnings(model);
}

TEST_F(SdfFiles, StrictWorldRefusesEveryToleratedSdformatFault)
{
  // One world per kind of tolerated fault (the table's warning rows): each loads by default, with
  // its warning, and strict_world refuses it with the same text and the world's name.
  ModelLoadOptions strict;
  strict.strict_world = true;
  const std::string lenient =
      write("lenient.world",
            "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\"><world name=\"w\">\n<model name=crate>"
            "<static>true</static><link name=\"l\"><collision name=\"c\"><geometry><box><size>1 1 1"
            "</size></box></geometry></collision></link></model></world></sdf>\n");
  const std::string friction =
      writeWorld("friction.world",
                 "<model name=\"m\"><static>true</static><link name=\"l\"><collision name=\"c\"><geometry><box>"
                 "<size>1 1 1</size></box></geometry>\n<surface><friction><ode><mu>-1</mu></ode></friction>"
                 "</surface></collision></link></model>");
  const std::string duplicate = writeWorld(
      "duplicate.world", boxModel("crate", "0 0 0.5 0 0 0", "1 1 1") + boxModel("crate", "5 0 0.5 0 0 0", "1 1 1"));
  const struct
  {
    std::string path;
    std::string fault;
  } cases[] = {
    { toleranceData("invalid_inertia.world"),
      "line 13: model 'cart' link 'chassis': A link named chassis has invalid inertia" },
    { lenient, "line 3: unquoted attribute value name=crate" },
    { friction, "line 5: world 'w' model 'm' link 'l' collision 'c' <surface><friction><ode><mu>" },
    { duplicate, "already exists" },
  };
  for (const auto& c : cases)
  {
    SCOPED_TRACE(c.path);
    const LoadedModel model = loadModel(c.path);
    EXPECT_EQ(warningsWith(model, { c.path + ": ", c.fault, "(tolerated: " }).size(), 1u) << allWarnings(model);
    expectError(c.path, { c.fault, "refused: strict_world is set; Gazebo 11 tolerates it: " }, strict);
  }
}

// ------------------------------------------------------------------------ still refused

TEST_F(SdfFiles, UnreadableValueInGeometryIsRefused)
{
  // A cylinder radius that is no number: the shape is unknown. (sdformat 12's only range inside
  // geometry, a plane's <size> >= 0 0, is never checked: it validates single numbers only.)
  const std::string path = writeWorld("w.world",
                                      "<model name=\"post\"><static>true</static><link name=\"l\">\n"
                                      "<collision name=\"c\"><geometry><cylinder><radius>wide</radius>"
                                      "<length>1</length></cylinder></geometry></collision></link></model>");
  expectError(path, { "not valid", "<radius>", "line 5", "wide" });
}

TEST_F(SdfFiles, UnreadablePoseIsRefused)
{
  const std::string path = writeWorld("w.world", boxModel("crooked", "0 0 zero 0 0 0", "1 1 1"));
  expectError(path, { "not valid", "<pose>" });
}

TEST_F(SdfFiles, MalformedXmlInAnIncludedModelNamesThatFile)
{
  write("broken_model/model.config",
        "<?xml version=\"1.0\"?><model><name>broken_model</name><sdf version=\"1.6\">model.sdf</sdf></model>");
  const std::string broken = write("broken_model/model.sdf",
                                   "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\">\n"
                                   "<model name=\"b\">\n<link name=\"l\">\n</model>\n</sdf>\n");
  const std::string path = writeWorld("w.world", "<include><uri>model://broken_model</uri></include>", "1.6");
  expectError(path, { "the included file " + broken, "not well-formed XML", "Line number=4", "name=link" });
}

TEST_F(SdfFiles, UnresolvedNestedIncludeIsRefused)
{
  // sdformat 12 only prints the error of an <include> inside an included file and leaves the
  // model out; a whole model would be missing from the map, so the load is refused, naming the
  // included file, the line of its <include> and the folders searched.
  write("outer/model.config",
        "<?xml version=\"1.0\"?><model><name>outer</name><sdf version=\"1.6\">model.sdf</sdf>"
        "</model>");
  write("outer/model.sdf", "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\">" +
                               modelWith("outer", "<include><uri>model://no_such_inner_model</uri></include>") +
                               "</sdf>\n");
  const std::string path = writeWorld("w.world", "<include><uri>model://outer</uri></include>", "1.6");
  expectError(path, { dir_ + "/outer/model.sdf line 2: <include> uri 'model://no_such_inner_model' cannot be resolved",
                      "looked for 'no_such_inner_model' in ", dir_ });
}

TEST_F(SdfFiles, NestedIncludesResolveThroughTheWorldsModelPaths)
{
  // outer (a box at the origin) includes inner (a box at x = 4) from the world's folder.
  write("outer/model.config",
        "<?xml version=\"1.0\"?><model><name>outer</name><sdf version=\"1.6\">model.sdf</sdf>"
        "</model>");
  write("outer/model.sdf",
        "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\">" +
            modelWith("outer", "<include><uri>model://inner</uri><pose>4 0 0 0 0 0</pose></include>") + "</sdf>\n");
  write("inner/model.config",
        "<?xml version=\"1.0\"?><model><name>inner</name><sdf version=\"1.6\">model.sdf</sdf>"
        "</model>");
  write("inner/model.sdf", "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\">" + modelWith("inner", "") + "</sdf>\n");
  const LoadedModel model = loadModel(writeWorld("w.world", "<include><uri>model://outer</uri></include>", "1.6"));
  EXPECT_EQ(model.mesh.size(), 24u);
  expectBounds(model.mesh, { -0.5, -0.5, -0.5 }, { 4.5, 0.5, 0.5 });
}

TEST_F(SdfFiles, IncludeCycleIsRefusedInsteadOfLoopingForever)
{
  // sdformat 12 recurses without end on a model that includes itself.
  write("loop/model.config",
        "<?xml version=\"1.0\"?><model><name>loop</name><sdf version=\"1.6\">model.sdf</sdf>"
        "</model>");
  const std::string loop = write("loop/model.sdf", "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\">" +
                                                       modelWith("loop",
                                                                 "<include><uri>model://loop</uri><name>again"
                                                                 "</name></include>") +
                                                       "</sdf>\n");
  const std::string path = writeWorld("w.world", "<include><uri>model://loop</uri></include>", "1.6");
  const auto start = std::chrono::steady_clock::now();
  expectError(path, { "cycle", loop + " -> " + loop });
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(20));
}

// ------------------------------------------------------------------------ the table itself

TEST(SdfToleranceTable, EveryFaultHasOneRuleWithAReason)
{
  using detail::SdfFault;
  using detail::Tolerance;
  const SdfFault faults[] = { SdfFault::MALFORMED_XML,
                              SdfFault::TINYXML_LENIENCY,
                              SdfFault::VALUE_IN_GEOMETRY,
                              SdfFault::VALUE_ELSEWHERE,
                              SdfFault::INCLUDE_UNRESOLVED,
                              SdfFault::PLACEMENT,
                              SdfFault::PARSE_OTHER,
                              SdfFault::GEOMETRY_INVALID,
                              SdfFault::INERTIA,
                              SdfFault::JOINT,
                              SdfFault::FRAME_GRAPH,
                              SdfFault::NAMES,
                              SdfFault::MODEL_WITHOUT_LINK,
                              SdfFault::ELEMENT_ELSEWHERE,
                              SdfFault::DEPRECATED,
                              SdfFault::MESH_MISSING,
                              SdfFault::SUBMESH_MISSING,
                              SdfFault::UNKNOWN };
  for (SdfFault fault : faults)
  {
    EXPECT_EQ(detail::toleranceRule(fault).fault, fault);
    EXPECT_GT(std::string(detail::toleranceRule(fault).why).size(), 10u);
  }
  // Geometry is never guessed: faults that leave it unknown are errors.
  for (SdfFault fault : { SdfFault::MALFORMED_XML, SdfFault::VALUE_IN_GEOMETRY, SdfFault::INCLUDE_UNRESOLVED,
                          SdfFault::GEOMETRY_INVALID, SdfFault::SUBMESH_MISSING, SdfFault::UNKNOWN })
    EXPECT_EQ(detail::toleranceRule(fault).decision, Tolerance::ERROR);
  EXPECT_EQ(detail::domFault(sdf::ErrorCode::LINK_INERTIA_INVALID, false), SdfFault::INERTIA);
  EXPECT_EQ(detail::domFault(sdf::ErrorCode::ELEMENT_MISSING, true), SdfFault::GEOMETRY_INVALID);
  EXPECT_EQ(detail::domFault(sdf::ErrorCode::ELEMENT_MISSING, false), SdfFault::ELEMENT_ELSEWHERE);
  EXPECT_EQ(detail::domFault(sdf::ErrorCode::URI_LOOKUP, false), SdfFault::INCLUDE_UNRESOLVED);
}

TEST(SdfToleranceTable, WhatShapesGeometry)
{
  EXPECT_TRUE(detail::shapesGeometry("sdf/world/model/link/collision/geometry/box/size"));
  EXPECT_TRUE(detail::shapesGeometry("sdf/world/model/link/pose"));
  EXPECT_TRUE(detail::shapesGeometry("sdf/model/link/collision/pose"));
  EXPECT_TRUE(detail::shapesGeometry("sdf/world/include/pose"));
  EXPECT_TRUE(detail::shapesGeometry("sdf/world/state/model/scale"));
  EXPECT_FALSE(detail::shapesGeometry("sdf/world/state/model/link/velocity"));
  EXPECT_FALSE(detail::shapesGeometry("sdf/world/model/link/collision/surface/friction/ode/mu"));
  EXPECT_FALSE(detail::shapesGeometry("sdf/world/model/link/sensor/pose"));
  EXPECT_FALSE(detail::shapesGeometry("sdf/world/model/joint/pose"));
  EXPECT_FALSE(detail::shapesGeometry("sdf/world/model/link/inertial/pose"));
  EXPECT_TRUE(detail::xmlPathShapesGeometry("/sdf/model[@name=\"a/geometry\"]/link[@name=\"l\"]/pose"));
  EXPECT_FALSE(detail::xmlPathShapesGeometry("/sdf/model[@name=\"geometry\"]/link[@name=\"l\"]/inertial/mass"));
}

// ------------------------------------------------------------------------ XML leniency rules

TEST(TinyXmlLeniency, DeclarationAfterACommentAndUnquotedValuesAreRepairedLineForLine)
{
  const std::string text =
      "<!-- licence\n  text -->\n<?xml version='1.0'?>\n<a b=one c=\"two\" d=3.5/>\n"
      "<!-- x --><e f=x/y g='it''s'/>\n";
  const detail::XmlScan scan = detail::scanXml(text);
  ASSERT_EQ(scan.leniencies.size(), 4u);
  EXPECT_EQ(scan.leniencies[0].line, 3);
  EXPECT_EQ(scan.leniencies[0].what.find("XML declaration"), 0u);
  EXPECT_EQ(scan.leniencies[1].what, "unquoted attribute value b=one");
  EXPECT_EQ(scan.leniencies[1].line, 4);
  EXPECT_EQ(scan.leniencies[2].what, "unquoted attribute value d=3.5");
  // TinyXML ends an unquoted value at '/': f=x, then "/y" is the parser's to refuse.
  EXPECT_EQ(scan.leniencies[3].what, "unquoted attribute value f=x");
  std::vector<detail::XmlEdit> edits;
  for (const auto& leniency : scan.leniencies)
    edits.push_back(leniency.edit);
  const std::string repaired = detail::applyXmlEdits(text, edits);
  EXPECT_EQ(std::count(repaired.begin(), repaired.end(), '\n'), std::count(text.begin(), text.end(), '\n'));
  EXPECT_NE(repaired.find("<a b=\"one\" c=\"two\" d=\"3.5\"/>"), std::string::npos) << repaired;
  EXPECT_EQ(repaired.find("<?xml"), std::string::npos) << repaired;
  // A declaration first, a quoted value with '>' and '/' inside, a CDATA section: nothing to repair.
  const detail::XmlScan clean =
      detail::scanXml("<?xml version=\"1.0\"?>\n<a b=\"x > y / z\"><![CDATA[ c=d <e f=g> ]]></a>\n");
  EXPECT_TRUE(clean.leniencies.empty());
  EXPECT_TRUE(clean.complete);
  ASSERT_EQ(clean.elements.size(), 1u);
  EXPECT_EQ(clean.elements[0].name, "a");
}

// ------------------------------------------------------------------------ load stages

TEST_F(SdfFiles, LoadStagesNameWhatTheyRead)
{
  // One world including one model folder with one mesh: parse (2 SDF files), meshes (1), triangles.
  write("crate/model.config",
        "<?xml version=\"1.0\"?><model><name>crate</name><sdf version=\"1.6\">model.sdf</sdf>"
        "</model>");
  write("crate/block.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  write("crate/model.sdf",
        "<?xml version=\"1.0\"?>\n<sdf version=\"1.6\"><model name=\"crate\"><static>true</static>"
        "<link name=\"l\"><collision name=\"c\"><geometry><mesh><uri>model://crate/block.obj</uri>"
        "</mesh></geometry></collision></link></model></sdf>\n");
  const LoadedModel model = loadModel(writeWorld("w.world", "<include><uri>model://crate</uri></include>", "1.6"));
  ASSERT_EQ(model.stages.size(), 3u);
  EXPECT_EQ(model.stages[0].name, "parse");
  EXPECT_NE(model.stages[0].detail.find("2 SDF files"), std::string::npos) << model.stages[0].detail;
  EXPECT_EQ(model.stages[1].name, "meshes");
  EXPECT_EQ(model.stages[1].detail, "1 mesh file");
  EXPECT_EQ(model.stages[2].name, "triangles");
  EXPECT_NE(model.stages[2].detail.find("1 triangles"), std::string::npos) << model.stages[2].detail;
  double sum = 0;
  for (const LoadStage& stage : model.stages)
  {
    EXPECT_GE(stage.seconds, 0.0);
    sum += stage.seconds;
  }
  EXPECT_LE(sum, model.load_seconds + 1e-9);
  const std::string line = model.timingSummary();
  EXPECT_EQ(line.rfind("loaded in ", 0), 0u) << line;
  for (const char* part : { ": parse ", "(sdformat ", ", meshes ", ", triangles " })
    EXPECT_NE(line.find(part), std::string::npos) << line;
}

}  // namespace
}  // namespace map_builder::core
