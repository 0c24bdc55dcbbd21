// The autogyro executable: everything is in jobs/cli.cc so that tests can drive it in-process.
#include <iostream>
#include <string>
#include <vector>

#include "jobs/cli.h"

int main(int argc, char** argv) {
  std::vector<std::string> arguments(argv + 1, argv + argc);
  return autogyro::jobs::run_cli(arguments, std::cout, std::cerr);
}
