// mlfb-hcs: 0D homogeneous cooling of a granular gas (see mlfb/hcs/program.hpp and docs/hcs.md).
#include "mlfb/hcs/program.hpp"

int main(int argc, char** argv) {
  return mlfb::hcs::hcs_main(argc, argv);
}
