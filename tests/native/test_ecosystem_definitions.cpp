/// @file test_ecosystem_definitions.cpp
/// @brief Ecosystem definitions files: the shipped library reads and compiles, the variable
/// catalogue has its documented order, every refusal names its field, and a file survives a
/// write and a read.
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <iterator>
#include <string>

#include "TempDir.h"
#include "atoll/core/Error.h"
#include "atoll/ecosystem/Definitions.h"
#include "atoll/ecosystem/Variables.h"
#include "atoll/io/EcosystemDefinitions.h"

using namespace Atoll;
using namespace Atoll::ecosystem;
using nlohmann::json;

namespace {

const std::string kLibrary = std::string(ATOLL_SOURCE_DIR) + "/presets/ecosystem/definitions.json";

// A small file written by hand: two materials, a point type and a curve type.
const char* const kSmall = R"json({
  "schema": "atoll.ecosystem-definitions",
  "version": 1,
  "description": "a test",
  "materials": {
    "sand": {"description": "grains", "diffusion": 0.5, "decay": 0.01, "transport": 0.8, "mass": 0.3, "hardness": 0.5},
    "coral": {"decay": 0.2}
  },
  "types": {
    "coral_colony": {
      "description": "a boulder",
      "skeleton": "point",
      "fitness": "gauss(depth, 10, 8) * (1 - smoothstep(0.3, 0.8, sand)) * smoothstep(0, 20, distance_reef)",
      "survival_threshold": 0.2,
      "target_radius": 3,
      "height_function": {"shape": "sphere", "category": "F", "height": 2, "radius": 3},
      "deposition": {"coral": 0.5},
      "absorption": {"sand": 0.1},
      "growth_time": 40,
      "currents": {"effect": "scale", "radius": 4, "strength": -0.2},
      "color": [1, 0.5, 0.25]
    },
    "reef": {
      "skeleton": "curve",
      "fitness": "coral",
      "fitting": "coral - abs(depth - 2)",
      "target_length": 200,
      "height_function": {"shape": "cylinder", "category": "A", "depth": 1, "radius": 8}
    }
  }
})json";

json small() { return json::parse(kSmall); }

// The InputError a reading of `doc` throws: its field and message; "accepted" if none.
struct Refusal {
  std::string field;
  std::string message;
};
Refusal refusalOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return {e.field(), e.what()};
  }
  return {"accepted", "accepted"};
}
Refusal readRefusal(const json& doc) {
  return refusalOf([&] { (void)io::readDefinitions(doc.dump()); });
}
Refusal compileRefusal(const json& doc) {
  return refusalOf([&] { (void)compileDefinitions(io::readDefinitions(doc.dump())); });
}

}  // namespace

TEST(EcosystemDefinitions, TheLibraryReadsAndCompiles) {
  const Definitions d = io::readDefinitionsFile(kLibrary);
  EXPECT_GE(d.materials.size(), 5u);
  EXPECT_GE(d.types.size(), 10u);
  for (const char* type : {"coral_polyp", "coral_colony", "reef", "lagoon_sand", "beach", "tree", "algae", "rock", "pebble",
                           "arch", "ripple", "canyon"}) {
    bool found = false;
    for (const auto& t : d.types) found = found || t.name == type;
    EXPECT_TRUE(found) << type;
  }
  for (const auto& t : d.types) EXPECT_FALSE(t.description.empty()) << t.name;
  for (const auto& m : d.materials) EXPECT_FALSE(m.description.empty()) << m.name;
  const CompiledDefinitions c = compileDefinitions(d, 7);
  ASSERT_EQ(c.types.size(), d.types.size());
  EXPECT_EQ(c.variables.size(), kBuiltinVariableCount + 2 * d.materials.size() + 3 * d.types.size());
  for (std::size_t k = 0; k < d.types.size(); ++k) {
    EXPECT_EQ(c.types[k].fitness.text(), d.types[k].fitness);
    EXPECT_EQ(c.types[k].fitting.text(), d.types[k].fitting.empty() ? d.types[k].fitness : d.types[k].fitting);
    EXPECT_EQ(c.types[k].fitness.kind(), ValueKind::Scalar);
  }
  EXPECT_EQ(c.typeIndex("reef") >= 0, true);
  EXPECT_EQ(c.materialIndex("no_such_material"), -1);
}

TEST(EcosystemDefinitions, CatalogueOrderAndKinds) {
  const auto vars = environmentVariables({"sand", "coral"}, {"reef", "lagoon"});
  const std::vector<std::pair<std::string, ValueKind>> expected{
      {"p", ValueKind::Vector},
      {"x", ValueKind::Scalar},
      {"y", ValueKind::Scalar},
      {"height", ValueKind::Scalar},
      {"depth", ValueKind::Scalar},
      {"slope", ValueKind::Scalar},
      {"normal", ValueKind::Vector},
      {"gradient", ValueKind::Vector},
      {"water_level", ValueKind::Scalar},
      {"current", ValueKind::Vector},
      {"speed", ValueKind::Scalar},
      {"time", ValueKind::Scalar},
      {"age", ValueKind::Scalar},
      {"temperature", ValueKind::Scalar},
      {"sand", ValueKind::Scalar},
      {"grad_sand", ValueKind::Vector},
      {"coral", ValueKind::Scalar},
      {"grad_coral", ValueKind::Vector},
      {"distance_reef", ValueKind::Scalar},
      {"direction_reef", ValueKind::Vector},
      {"inside_reef", ValueKind::Scalar},
      {"distance_lagoon", ValueKind::Scalar},
      {"direction_lagoon", ValueKind::Vector},
      {"inside_lagoon", ValueKind::Scalar},
  };
  ASSERT_EQ(vars.size(), expected.size());
  for (std::size_t k = 0; k < vars.size(); ++k) {
    EXPECT_EQ(vars[k].name, expected[k].first) << k;
    EXPECT_EQ(vars[k].kind, expected[k].second) << k;
  }
  EXPECT_EQ(builtinVariables().size(), kBuiltinVariableCount);
  EXPECT_EQ(vars[variableIndex(Builtin::Age)].name, "age");
  EXPECT_EQ(vars[variableIndex(Builtin::Temperature)].name, "temperature");
  EXPECT_EQ(kBuiltinVariableCount, 14u);
  EXPECT_EQ(vars[variableIndex(Builtin::Current)].name, "current");
  EXPECT_EQ(vars[materialVariable(1)].name, "coral");
  EXPECT_EQ(vars[materialGradientVariable(0)].name, "grad_sand");
  EXPECT_EQ(vars[typeDistanceVariable(2, 1)].name, "distance_lagoon");
  EXPECT_EQ(vars[typeDirectionVariable(2, 0)].name, "direction_reef");
  EXPECT_EQ(vars[typeInsideVariable(2, 1)].name, "inside_lagoon");
}

TEST(EcosystemDefinitions, NamesAreIdentifiersAndUnique) {
  auto names = [](std::vector<std::string> m, std::vector<std::string> t) {
    return refusalOf([&] { (void)environmentVariables(m, t); });
  };
  EXPECT_EQ(names({"Sand"}, {}).field, "materials.Sand");
  EXPECT_NE(names({"Sand"}, {}).message.find("not a valid material name"), std::string::npos);
  EXPECT_EQ(names({}, {"2reef"}).field, "types.2reef");
  EXPECT_EQ(names({}, {"coral-reef"}).field, "types.coral-reef");
  EXPECT_EQ(names({"depth"}, {}).field, "materials.depth");  // a built-in
  EXPECT_NE(names({"depth"}, {}).message.find("built-in"), std::string::npos);
  EXPECT_EQ(names({"gauss"}, {}).field, "materials.gauss");  // a function
  EXPECT_EQ(names({"sand"}, {"sand"}).field, "types.sand");  // a material and a type
  EXPECT_NE(names({"sand"}, {"sand"}).message.find("unique"), std::string::npos);
  EXPECT_EQ(names({"sand", "sand"}, {}).field, "materials.sand");
  // A derived variable that clashes: the type reef's distance_reef is the material's name.
  const Refusal clash = names({"distance_reef"}, {"reef"});
  EXPECT_EQ(clash.field, "types.reef");
  EXPECT_NE(clash.message.find("distance_reef"), std::string::npos);
  EXPECT_EQ(names({"_private", "sand2"}, {"reef_a"}).field, "accepted");
  EXPECT_TRUE(isValidName("coral_colony"));
  EXPECT_FALSE(isValidName(""));
  EXPECT_FALSE(isValidName(std::string(65, 'a')));
}

TEST(EcosystemDefinitions, EveryRefusalNamesItsField) {
  struct Case {
    const char* what;
    std::function<void(json&)> edit;
    const char* field;
    const char* mentions;
  };
  const std::vector<Case> cases{
      {"negative decay", [](json& d) { d["materials"]["sand"]["decay"] = -0.1; }, "materials.sand.decay", "]0, 1]"},
      {"zero decay", [](json& d) { d["materials"]["sand"]["decay"] = 0; }, "materials.sand.decay", "steady state"},
      {"decay above 1", [](json& d) { d["materials"]["sand"]["decay"] = 1.5; }, "materials.sand.decay", "]0, 1]"},
      {"negative diffusion", [](json& d) { d["materials"]["sand"]["diffusion"] = -1; }, "materials.sand.diffusion", ">= 0"},
      {"negative transport", [](json& d) { d["materials"]["coral"]["transport"] = -1; }, "materials.coral.transport", ">= 0"},
      {"height in category A", [](json& d) { d["types"]["reef"]["height_function"]["height"] = 3; },
       "types.reef.height_function.height", "takes a depth"},
      {"zero hardness", [](json& d) { d["materials"]["coral"]["hardness"] = 0; }, "materials.coral.hardness", "> 0"},
      {"decay as text", [](json& d) { d["materials"]["sand"]["decay"] = "fast"; }, "materials.sand.decay", "string \"fast\""},
      {"unknown material in deposition", [](json& d) { d["types"]["coral_colony"]["deposition"]["snad"] = 1; },
       "types.coral_colony.deposition.snad", "did you mean 'sand'"},
      {"unknown material far from any", [](json& d) { d["types"]["coral_colony"]["absorption"]["lava"] = 1; },
       "types.coral_colony.absorption.lava", "materials: coral, sand"},
      {"negative deposition", [](json& d) { d["types"]["coral_colony"]["deposition"]["sand"] = -2; },
       "types.coral_colony.deposition.sand", ">= 0"},
      {"zero target radius", [](json& d) { d["types"]["coral_colony"]["target_radius"] = 0; }, "types.coral_colony.target_radius",
       "> 0"},
      {"negative target length", [](json& d) { d["types"]["reef"]["target_length"] = -5; }, "types.reef.target_length", "> 0"},
      {"missing target", [](json& d) { d["types"]["reef"].erase("target_length"); }, "types.reef.target_length", "is missing"},
      {"target of another skeleton", [](json& d) { d["types"]["reef"]["target_area"] = 10; }, "types.reef.target_area",
       "target_length"},
      {"threshold above 1", [](json& d) { d["types"]["reef"]["survival_threshold"] = 1.5; }, "types.reef.survival_threshold",
       "[0, 1["},
      {"negative threshold", [](json& d) { d["types"]["reef"]["survival_threshold"] = -0.5; }, "types.reef.survival_threshold",
       "[0, 1["},
      {"negative growth time", [](json& d) { d["types"]["reef"]["growth_time"] = -1; }, "types.reef.growth_time", ">= 0"},
      {"bad skeleton", [](json& d) { d["types"]["reef"]["skeleton"] = "line"; }, "types.reef.skeleton", "point, curve, region"},
      {"missing fitness", [](json& d) { d["types"]["reef"].erase("fitness"); }, "types.reef.fitness", "is missing"},
      {"empty fitness", [](json& d) { d["types"]["reef"]["fitness"] = "  "; }, "types.reef.fitness", "empty"},
      {"bad shape", [](json& d) { d["types"]["reef"]["height_function"]["shape"] = "pyramid"; },
       "types.reef.height_function.shape", "cone"},
      {"bad category", [](json& d) { d["types"]["reef"]["height_function"]["category"] = "B"; },
       "types.reef.height_function.category", "G, A, F"},
      {"depth outside A", [](json& d) { d["types"]["coral_colony"]["height_function"]["depth"] = 3; },
       "types.coral_colony.height_function.depth", "only for category \"A\""},
      {"zero shape radius", [](json& d) { d["types"]["reef"]["height_function"]["radius"] = 0; },
       "types.reef.height_function.radius", "> 0"},
      {"none with a radius",
       [](json& d) {
         d["types"]["reef"]["height_function"] = {{"shape", "none"}, {"radius", 2}};
       },
       "types.reef.height_function.radius", "unknown key"},
      {"bad current effect", [](json& d) { d["types"]["coral_colony"]["currents"]["effect"] = "push"; },
       "types.coral_colony.currents.effect", "none, scale, grab"},
      {"zero Kelvinlet radius", [](json& d) { d["types"]["coral_colony"]["currents"]["radius"] = 0; },
       "types.coral_colony.currents.radius", "> 0"},
      {"colour out of range", [](json& d) { d["types"]["coral_colony"]["color"][1] = 2; }, "types.coral_colony.color[1]",
       "[0, 1]"},
      {"colour of two values",
       [](json& d) {
         d["types"]["coral_colony"]["color"] = {1, 0};
       },
       "types.coral_colony.color", "2 values"},
      {"bad material name", [](json& d) { d["materials"]["Sand"] = json::object(); }, "materials.Sand", "not a valid"},
      {"a type named as a material", [](json& d) { d["types"]["sand"] = d["types"]["reef"]; }, "types.sand", "unique"},
      {"bad version", [](json& d) { d["version"] = 2; }, "version", "version 2 is not supported"},
      {"version as text", [](json& d) { d["version"] = "1"; }, "version", "integer"},
      {"missing version", [](json& d) { d.erase("version"); }, "version", "is missing"},
      {"bad schema", [](json& d) { d["schema"] = "atoll.scene"; }, "schema", "atoll.ecosystem-definitions"},
      {"unknown top-level key", [](json& d) { d["zz_not_a_key"] = 1; }, "zz_not_a_key", "known keys: schema, version"},
      {"unknown material key", [](json& d) { d["materials"]["sand"]["density"] = 1; }, "materials.sand.density",
       "known keys: description, diffusion, decay"},
      {"unknown type key", [](json& d) { d["types"]["reef"]["radius"] = 1; }, "types.reef.radius", "known keys:"},
      {"materials not an object", [](json& d) { d["materials"] = json::array(); }, "materials", "must be an object"},
  };
  for (const Case& c : cases) {
    json d = small();
    c.edit(d);
    const Refusal r = readRefusal(d);
    EXPECT_EQ(r.field, c.field) << c.what << ": " << r.message;
    EXPECT_NE(r.message.find(c.mentions), std::string::npos) << c.what << ": " << r.message;
  }
}

TEST(EcosystemDefinitions, NotJsonAndKeysGivenTwice) {
  const Refusal notJson = refusalOf([] { (void)io::readDefinitions("{\"schema\": "); });
  EXPECT_EQ(notJson.field, "definitions");
  EXPECT_NE(notJson.message.find("not valid JSON"), std::string::npos);
  std::string twice = kSmall;
  twice.replace(twice.find("\"coral\": {\"decay\": 0.2}"), 0, "\"coral\": {\"decay\": 0.3},\n");
  const Refusal dup = refusalOf([&] { (void)io::readDefinitions(twice); });
  EXPECT_EQ(dup.field, "materials.coral") << dup.message;
  EXPECT_NE(dup.message.find("given twice"), std::string::npos);
  EXPECT_THROW((void)io::readDefinitionsFile("/nonexistent/definitions.json"), IoError);
}

TEST(EcosystemDefinitions, ExpressionErrorsNameTheirFieldAndColumn) {
  {
    json d = small();
    d["types"]["reef"]["fitness"] = "coral * (depth + ";
    const Refusal r = compileRefusal(d);
    EXPECT_EQ(r.field, "types.reef.fitness") << r.message;
    EXPECT_NE(r.message.find("column"), std::string::npos) << r.message;
  }
  {
    json d = small();
    d["types"]["reef"]["fitness"] = "coral * depht";
    try {
      (void)compileDefinitions(io::readDefinitions(d.dump()));
      ADD_FAILURE() << "accepted an unknown variable";
    } catch (const ExpressionError& e) {
      EXPECT_EQ(e.field(), "types.reef.fitness");
      EXPECT_EQ(e.column(), 9) << e.what();
      EXPECT_NE(std::string(e.what()).find("depth"), std::string::npos) << e.what();  // did you mean
    }
  }
  {
    json d = small();
    d["types"]["reef"]["fitting"] = "distance_coral_colony + slope + normal";  // scalar + vector
    const Refusal r = compileRefusal(d);
    EXPECT_EQ(r.field, "types.reef.fitting") << r.message;
    EXPECT_NE(r.message.find("column"), std::string::npos) << r.message;
  }
  {
    json d = small();
    d["types"]["reef"]["fitness"] = "direction_coral_colony";  // a vector, not a score
    EXPECT_EQ(compileRefusal(d).field, "types.reef.fitness");
  }
  {
    json d = small();  // a type's variables are there for the others: inside_, direction_, grad_
    d["types"]["reef"]["fitness"] = "inside_coral_colony + length(direction_reef) + length(grad_sand) + age / 10";
    EXPECT_EQ(compileRefusal(d).field, "accepted");
  }
}

TEST(EcosystemDefinitions, ValuesOfTheSmallFile) {
  const Definitions d = io::readDefinitions(kSmall);
  ASSERT_EQ(d.materials.size(), 2u);
  EXPECT_EQ(d.materials[0].name, "coral");  // in the order of their names
  EXPECT_DOUBLE_EQ(d.materials[0].decay, 0.2);
  EXPECT_DOUBLE_EQ(d.materials[0].diffusion, MaterialDefinition{}.diffusion);
  EXPECT_DOUBLE_EQ(d.materials[1].transport, 0.8);
  EXPECT_DOUBLE_EQ(d.materials[1].hardness, 0.5);
  ASSERT_EQ(d.types.size(), 2u);
  const ObjectTypeDefinition& colony = d.types[0];
  EXPECT_EQ(colony.name, "coral_colony");
  EXPECT_EQ(colony.skeleton, SkeletonKind::Point);
  EXPECT_DOUBLE_EQ(colony.targetSize, 3.0);
  EXPECT_EQ(colony.heightFunction.shape, CoarseShape::Dome);  // "sphere" is a dome
  EXPECT_EQ(colony.heightFunction.category, HeightCategory::Surface);
  ASSERT_EQ(colony.deposition.size(), 1u);
  EXPECT_EQ(colony.deposition[0].material, "coral");
  EXPECT_EQ(colony.currents.effect, CurrentEffect::Scale);
  EXPECT_DOUBLE_EQ(colony.currents.strength, -0.2);
  EXPECT_TRUE(colony.fitting.empty());
  const ObjectTypeDefinition& reef = d.types[1];
  EXPECT_EQ(reef.skeleton, SkeletonKind::Curve);
  EXPECT_EQ(reef.heightFunction.category, HeightCategory::Altitude);
  EXPECT_DOUBLE_EQ(reef.heightFunction.amplitude, 1.0);    // the depth of its top
  EXPECT_DOUBLE_EQ(colony.heightFunction.amplitude, 2.0);  // the height of the bump
  EXPECT_DOUBLE_EQ(reef.survivalThreshold, ObjectTypeDefinition{}.survivalThreshold);
  EXPECT_EQ(reef.currents.effect, CurrentEffect::None);
}

TEST(EcosystemDefinitions, RoundTrip) {
  const Definitions d = io::readDefinitions(kSmall);
  const std::string written = io::definitionsToJson(d);
  const Definitions back = io::readDefinitions(written);
  EXPECT_TRUE(back == d);
  EXPECT_EQ(io::definitionsToJson(back), written);
  // Through a file too, and the library itself.
  Atoll::testing::TempDir dir("ecodefs");
  {
    std::ofstream out(dir.file("defs.json"));
    out << written;
  }
  EXPECT_TRUE(io::readDefinitionsFile(dir.file("defs.json")) == d);
  const Definitions library = io::readDefinitionsFile(kLibrary);
  EXPECT_TRUE(io::readDefinitions(io::definitionsToJson(library)) == library);
}

TEST(EcosystemDefinitions, EngineValidationWithoutJson) {
  Definitions d;
  d.materials.push_back({"sand", "", 0.5, 0.01, 0.8, 0.3, 1.0});
  ObjectTypeDefinition t;
  t.name = "dune";
  t.skeleton = SkeletonKind::Region;
  t.fitness = "sand";
  t.targetSize = 100.0;
  t.deposition.push_back({"sand", 0.1});
  d.types.push_back(t);
  EXPECT_NO_THROW(validateDefinitions(d));

  Definitions bad = d;
  bad.types[0].targetSize = -1.0;
  EXPECT_EQ(refusalOf([&] { validateDefinitions(bad); }).field, "types.dune.target_area");
  bad = d;
  bad.types[0].deposition.push_back({"sand", 0.2});
  EXPECT_EQ(refusalOf([&] { validateDefinitions(bad); }).field, "types.dune.deposition.sand");
  bad = d;
  bad.materials[0].decay = std::nan("");
  EXPECT_EQ(refusalOf([&] { validateDefinitions(bad); }).field, "materials.sand.decay");
  bad = d;
  bad.types[0].heightFunction.shape = CoarseShape::Plateau;
  bad.types[0].heightFunction.radius = 0.0;
  EXPECT_EQ(refusalOf([&] { validateDefinitions(bad); }).field, "types.dune.height_function.radius");
  bad.types[0].heightFunction.shape = CoarseShape::None;  // a shape of none ignores its radius
  EXPECT_NO_THROW(validateDefinitions(bad));
  EXPECT_DOUBLE_EQ(transportProperties(d.materials[0]).fluidFactor, 0.8);

  // Each type has its own seed, the same whatever the order of the types.
  EXPECT_NE(typeSeed(1, "tree"), typeSeed(1, "algae"));
  EXPECT_NE(typeSeed(1, "tree"), typeSeed(2, "tree"));
  EXPECT_EQ(typeSeed(1, "tree"), typeSeed(1, "tree"));
}

TEST(EcosystemDefinitions, TheDocExampleReadsAndCompiles) {
  std::ifstream in(std::string(ATOLL_SOURCE_DIR) + "/docs/ecosystem-definitions.md");
  const std::string doc((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t start = doc.find("```json\n");
  ASSERT_NE(start, std::string::npos);
  const std::size_t end = doc.find("```", start + 8);
  const Definitions d = io::readDefinitions(doc.substr(start + 8, end - start - 8));
  EXPECT_EQ(d.types.size(), 2u);
  EXPECT_EQ(compileDefinitions(d).types.size(), 2u);
}
