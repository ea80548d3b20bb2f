// tinygltf as genusmap builds it: every file of genusmap that names tinygltf includes this header,
// never <tiny_gltf.h> directly, so that all of them see the same configuration.
//
// genusmap compiles tinygltf's parser and writer into libgenusmap_io itself
// (tinygltf_implementation.cpp) instead of linking Debian's libtinygltf.so, and hides every tinygltf
// symbol, the header's inline ones too: none is exported, none is taken from another library.
// Debian's libdraco, which Assimp loads, carries a tinygltf of its own under the same symbol names
// and with a different class layout. With shared symbols, whichever of the two the dynamic loader
// met first served every caller in the process, and with Draco's the reader corrupted the heap.
//
// Configuration: no stb image codecs (genusmap never decodes or encodes pixels, it passes image
// bytes through), and no reading of images referenced by URI (the reader keeps the URI).
#pragma once

#ifndef TINYGLTF_NO_STB_IMAGE
#define TINYGLTF_NO_STB_IMAGE
#endif
#ifndef TINYGLTF_NO_STB_IMAGE_WRITE
#define TINYGLTF_NO_STB_IMAGE_WRITE
#endif
#ifndef TINYGLTF_NO_EXTERNAL_IMAGE
#define TINYGLTF_NO_EXTERNAL_IMAGE
#endif

// The standard library and JSON headers first, with their own visibility, so that only tinygltf's
// declarations fall inside the hidden region.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#pragma GCC visibility push(hidden)
#include <tiny_gltf.h>
#pragma GCC visibility pop

/// A function of libgenusmap_io that takes or returns tinygltf types and is called from outside it
/// (the test suite's glTF player): the compiler would otherwise hide it with the types.
#define GENUSMAP_GLTF_API __attribute__((visibility("default")))
/// A class of libgenusmap_io that holds tinygltf types and never leaves it.
#define GENUSMAP_GLTF_INTERNAL __attribute__((visibility("hidden")))
