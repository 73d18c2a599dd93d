#include <dem/parameters.h>

#include <gtest/gtest.h>

#include <tests/support/input_error.h>

using testing_support::input_error_of;

TEST(Range, OpenAndClosedEnds)
{
  const base::Range filling{0, 0.6, true};
  EXPECT_FALSE(filling.contains(0));
  EXPECT_TRUE(filling.contains(1e-9));
  EXPECT_TRUE(filling.contains(0.6));
  EXPECT_FALSE(filling.contains(0.6000001));
  EXPECT_EQ(filling.to_string(), "(0, 0.6]");
  EXPECT_EQ((base::Range{1}.to_string()), "[1, inf)");
}

TEST(Parameters, DefaultsAreTheSeedsTable1AndValid)
{
  const dem::SimulationParameters simulation;
  EXPECT_EQ(simulation.time_step, 1e-7);
  EXPECT_EQ(simulation.contact.normal_stiffness, 100);
  EXPECT_EQ(simulation.contact.tangential_stiffness, 80);
  EXPECT_EQ(simulation.contact.normal_damping, 5e-5);
  EXPECT_EQ(simulation.contact.friction_coefficient, 0.5);
  EXPECT_EQ(simulation.density, 3500);
  EXPECT_NO_THROW(simulation.validate());
  EXPECT_NO_THROW(dem::SampleParameters{}.validate());
  EXPECT_NO_THROW(dem::DrumParameters{}.validate());
}

TEST(Parameters, OutOfRangeValuesNameKeyValueAndRange)
{
  dem::SampleParameters sample;
  sample.filling_degree = 0;
  EXPECT_EQ(input_error_of([&] { sample.validate(); }),
            "Sample/Filling degree = 0 is outside the allowed range (0, 0.6]");
  sample.filling_degree = 0.61;
  EXPECT_NE(input_error_of([&] { sample.validate(); }), "");
  sample.filling_degree = 0.6;
  EXPECT_EQ(input_error_of([&] { sample.validate(); }), "");

  sample.size_ratio = 0.9;
  EXPECT_NE(input_error_of([&] { sample.validate(); }).find("Sample/Size ratio = 0.9"),
            std::string::npos);
  sample.size_ratio = 3;
  sample.n_size_classes = 1;
  EXPECT_NE(input_error_of([&] { sample.validate(); }).find("Number of size classes"),
            std::string::npos);

  dem::SimulationParameters simulation;
  simulation.contact.normal_stiffness = -1;
  EXPECT_EQ(input_error_of([&] { simulation.validate(); }),
            "DEM/Normal stiffness = -1 is outside the allowed range (0, inf)");

  dem::DrumParameters drum;
  drum.froude_number = 1;
  EXPECT_NE(input_error_of([&] { drum.validate(); }), "");
}

TEST(EnumNames, OneTableForPatternParsingAndPrinting)
{
  EXPECT_EQ(base::selection_pattern(dem::dashpot_integration_names), "explicit|implicit");
  EXPECT_EQ(base::parse_enum(dem::wall_model_names, "analytic", "DEM/Wall model"),
            dem::WallModel::analytic);
  EXPECT_EQ(base::to_string(dem::wall_model_names, dem::WallModel::mesh), "mesh");
  EXPECT_EQ(
      input_error_of([] { base::parse_enum(dem::wall_model_names, "stl", "DEM/Wall model"); }),
      "DEM/Wall model = stl is not one of mesh|analytic");
}
