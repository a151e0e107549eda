// xcsf-arm: the command line (cli/app.hpp). A thin main: parse the flags, call the libraries, map
// exceptions to exit codes.

#include "cli/app.hpp"

int main(int argc, char** argv) {
  return xcsfarm::cli::run(argc, argv);
}
