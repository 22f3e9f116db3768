// appell_make_models DIR: writes the generated bundled models (the FANUC LR Mate 200iC/5H
// URDF and its link meshes) under DIR, normally the source tree's models/.
#include <iostream>

#include "model/fanuc_lrmate.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: appell_make_models MODELS_DIR\n";
    return 2;
  }
  try {
    appell::model::writeFanucModel(std::string(argv[1]) + "/fanuc_lrmate200ic5h");
  } catch (const std::exception& e) {
    std::cerr << "appell_make_models: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
