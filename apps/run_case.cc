// run_case: the command-line entry point of the drum segregation framework.
// Everything it does lives in coupling::run_case so that tests can drive it too.

#include <coupling/pipeline.h>

#include <iostream>

int main(int argc, char **argv)
{
  return coupling::run_case(std::vector<std::string>(argv + 1, argv + argc), std::cout, std::cerr);
}
