#include <coupling/case_parameters.h>

#include <gtest/gtest.h>

#include <tests/support/input_error.h>

#include <fstream>
#include <sstream>

using testing_support::input_error_of;

namespace
{
  namespace fs = std::filesystem;

  fs::path write_prm(const std::string &name, const std::string &text)
  {
    const fs::path path = fs::temp_directory_path() / ("drum_test_" + name + ".prm");
    std::ofstream(path) << text;
    return path;
  }
} // namespace

TEST(CaseParameters, FilesPresetsAndOverridesApplyInOrder)
{
  coupling::CaseParameters parameters;
  parameters.parse_file(write_prm("case_order", "subsection DEM\n"
                                                "  set Normal stiffness = 250\n"
                                                "  set Dashpot integration = explicit\n"
                                                "end\n"
                                                "subsection Sample\n"
                                                "  set Number of particles = 1234\n"
                                                "end\n"));
  parameters.parse_override("DEM/Normal stiffness=10");
  parameters.parse_override("Drum/Froude number=0.5");

  EXPECT_EQ(parameters.simulation.contact.normal_stiffness, 10);
  EXPECT_EQ(parameters.simulation.contact.dashpot_integration,
            dem::DashpotIntegration::explicit_update);
  EXPECT_EQ(parameters.sample.n_particles, 1234);
  EXPECT_EQ(parameters.drum.froude_number, 0.5);
  EXPECT_EQ(parameters.simulation.contact.tangential_stiffness, 80); // the seed's default
  EXPECT_NO_THROW(parameters.validate());
}

TEST(CaseParameters, PrintedParametersReadBackToTheSameValues)
{
  coupling::CaseParameters original;
  original.parse_override("Sample/Minimum diameter=1.25e-5");
  original.parse_override("DEM/Wall model=analytic");
  original.parse_override("Output/Directory=runs/a b");
  std::ostringstream printed;
  original.print_prm(printed);

  coupling::CaseParameters copy;
  copy.parse_file(write_prm("round_trip", printed.str()));
  EXPECT_EQ(copy.to_json(), original.to_json());
  EXPECT_EQ(copy.sample.minimum_diameter, 1.25e-5);
  EXPECT_EQ(copy.simulation.wall_model, dem::WallModel::analytic);
  EXPECT_EQ(copy.output.directory, "runs/a b");
}

TEST(CaseParameters, JsonHoldsTypedValuesBySection)
{
  coupling::CaseParameters parameters;
  const nlohmann::json json = parameters.to_json();
  EXPECT_EQ(json["Sample"]["Number of particles"], 50000);
  EXPECT_TRUE(json["Sample"]["Number of particles"].is_number_integer());
  EXPECT_EQ(json["DEM"]["Time step"], 1e-7);
  EXPECT_EQ(json["DEM"]["Dashpot integration"], "implicit");
  EXPECT_EQ(json["Drum"]["Froude number"], 0.25);
}

TEST(CaseParameters, ErrorsNameFileLineParameterAndRange)
{
  coupling::CaseParameters parameters;
  const fs::path file = write_prm("bad_entry", "subsection DEM\n"
                                               "  set Normal stiffness = 100\n"
                                               "  set Normal stifness = 100\n"
                                               "end\n");
  const std::string unknown = input_error_of([&] { parameters.parse_file(file); });
  EXPECT_NE(unknown.find("Line <3> of file <" + file.string() + ">"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("Normal stifness"), std::string::npos) << unknown;

  const std::string range =
      input_error_of([&] { parameters.parse_override("Sample/Filling degree=0.7"); });
  EXPECT_EQ(range.rfind("--set \"Sample/Filling degree=0.7\": ", 0), 0u) << range;
  EXPECT_NE(range.find("0...0.6"), std::string::npos) << range;

  EXPECT_NE(input_error_of([&] { parameters.parse_override("no equals sign"); }), "");
  EXPECT_NE(input_error_of([&] { parameters.parse_file("/nonexistent/case.prm"); }), "");
}

TEST(CaseParameters, PerClassClosureWithCaseValuesNeedsAProfileValuePerClass)
{
  coupling::CaseParameters parameters;
  parameters.parse_override("Continuum/Closure=per class");
  parameters.parse_override("Continuum/Model coefficients=case");
  parameters.parse_override("Continuum/Class segregation profile=0, 1, 2");
  EXPECT_EQ(parameters.continuum.class_profile, (std::vector<double>{0, 1, 2}));
  const std::string missing = input_error_of([&] { parameters.validate(); });
  EXPECT_NE(missing.find("Continuum/Class segregation profile: 3 values"), std::string::npos)
      << missing;
  EXPECT_NE(missing.find("Number of size classes = 5"), std::string::npos) << missing;
  parameters.parse_override(
      "Continuum/Class segregation profile=0, 5.3e-6, 6.1e-6, 7.6e-6, 1.5e-5");
  EXPECT_NO_THROW(parameters.validate());
  // A fitted profile needs none from the case.
  parameters.parse_override("Continuum/Class segregation profile=");
  parameters.parse_override("Continuum/Model coefficients=kinematic fit");
  EXPECT_TRUE(parameters.continuum.class_profile.empty());
  EXPECT_NO_THROW(parameters.validate());
  EXPECT_NE(input_error_of(
                [&] { parameters.parse_override("Continuum/Class segregation profile=0, one"); }),
            "");
}

TEST(CaseParameters, MarkdownListsEveryParameterWithUnitAndRange)
{
  coupling::CaseParameters parameters;
  std::ostringstream markdown;
  parameters.print_markdown(markdown);
  const std::string text = markdown.str();
  for (const std::string expected :
       {"## Sample", "## Drum", "## DEM", "## Output",
        "| `Normal stiffness` | `100` | N/m | (0, inf) |",
        "| `Filling degree` | `0.2` | 1 | (0, 0.6] |",
        "| `Dashpot integration` | `implicit` | - | explicit|implicit |"})
    EXPECT_NE(text.find(expected), std::string::npos) << expected;
}

TEST(CaseParameters, TheContactLawAndItsClassPairsAreSetInTheFile)
{
  coupling::CaseParameters parameters;
  parameters.parse_file(write_prm("case_law", "subsection DEM\n"
                                              "  set Contact model = hertz-mindlin\n"
                                              "  set Young's modulus = 2e8\n"
                                              "  set Poisson's ratio = 0.25\n"
                                              "  set Class pair coefficients = 0 4: friction "
                                              "coefficient 0.3; 1 wall: restitution "
                                              "coefficient 0.7\n"
                                              "end\n"));
  EXPECT_EQ(parameters.simulation.contact.contact_model, dem::ContactModel::hertz_mindlin);
  EXPECT_EQ(parameters.simulation.contact.young_modulus, 2e8);
  EXPECT_EQ(parameters.simulation.contact.poisson_ratio, 0.25);
  EXPECT_NO_THROW(parameters.validate());
  // Five classes (the default): class 5 does not exist.
  parameters.parse_override("DEM/Class pair coefficients=0 5: friction coefficient 0.3");
  const std::string message = input_error_of([&] { parameters.validate(); });
  EXPECT_NE(message.find("DEM/Class pair coefficients"), std::string::npos) << message;
  EXPECT_NE(message.find("Sample/Number of size classes"), std::string::npos) << message;
}
