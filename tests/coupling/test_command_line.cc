#include <coupling/command_line.h>

#include <base/input_error.h>

#include <gtest/gtest.h>

using coupling::parse_command_line;

TEST(CommandLine, EveryOptionIsRead)
{
  const auto line = parse_command_line({"cases/drum_alpha5", "--mode", "dem", "--preset", "quick",
                                        "--set", "A/B=1", "--set", "C=2", "--output", "out",
                                        "--threads", "2", "--resume", "--quiet"});
  EXPECT_EQ(line.case_directory, "cases/drum_alpha5");
  EXPECT_EQ(line.mode, coupling::Mode::dem);
  EXPECT_EQ(line.preset, "quick");
  EXPECT_EQ(line.overrides, (std::vector<std::string>{"A/B=1", "C=2"}));
  EXPECT_EQ(line.output_directory, "out");
  EXPECT_EQ(line.threads, 2);
  EXPECT_TRUE(line.resume);
  EXPECT_TRUE(line.quiet);
  EXPECT_FALSE(line.validate_only);

  const auto fit = parse_command_line({"c", "--mode", "fit", "--from", "runs/dem"});
  EXPECT_EQ(fit.from_directory, "runs/dem");
  EXPECT_FALSE(fit.overwrite);
  EXPECT_TRUE(parse_command_line({"c", "--overwrite"}).overwrite);
}

TEST(CommandLine, HelpAndParameterListNeedNoCase)
{
  EXPECT_TRUE(parse_command_line({"--help"}).help);
  EXPECT_TRUE(parse_command_line({"--print-parameters"}).print_parameters);
  EXPECT_NE(coupling::usage().find("full|dem|fit"), std::string::npos);
}

TEST(CommandLine, ContradictionsAndTyposAreRefused)
{
  for (const std::vector<std::string> &arguments :
       std::vector<std::vector<std::string>>{{},
                                             {"c", "--mode", "all"},
                                             {"c", "--mode"},
                                             {"c", "--mode", "fit"},
                                             {"c", "--from", "d"},
                                             {"c", "--threads", "0"},
                                             {"c", "--threads", "2x"},
                                             {"c", "--max-wall-time", "0"},
                                             {"c", "--max-wall-time", "1h"},
                                             {"c", "--presets", "quick"},
                                             {"c", "--resume", "--overwrite"},
                                             {"c", "d"}})
    EXPECT_THROW(parse_command_line(arguments), base::InputError)
        << ::testing::PrintToString(arguments);
}
