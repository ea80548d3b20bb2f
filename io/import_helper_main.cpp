// genusmap-import: the process in which genusmap's reader runs Assimp (see assimp_reader.cpp), so
// that a loader crashing on a malformed file takes only this process down.
#include "import_helper.h"

int main(int argc, char** argv) { return genusmap::io::import_helper_main(argc, argv); }
