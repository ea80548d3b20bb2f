// tinygltf's parser and writer, compiled into libgenusmap_io with hidden symbols (tinygltf.h says
// why genusmap does not link Debian's libtinygltf.so).
#define TINYGLTF_IMPLEMENTATION
#include "tinygltf.h"
