# Imports a glTF file with Blender's own glTF add-on and prints what came in, as one JSON line
# "RESULT {...}": meshes, meshes with shape keys, UV layers, colour attributes, materials, images,
# actions, KHR_materials_variants variants, the triangles of all meshes, or the import's error.
# Usage: blender -b --factory-startup --python scripts/blender_import.py -- FILE.glb
# Debian's Blender 3.4 add-on still calls numpy.bool, which Debian's numpy 1.24 no longer has:
# the alias is put back first (the same fix a user of Debian's Blender needs in a startup script).
import json
import sys

import bpy
import numpy

if not hasattr(numpy, "bool"):
    numpy.bool = bool

path = sys.argv[sys.argv.index("--") + 1]
bpy.ops.wm.read_factory_settings(use_empty=True)
out = {"file": path, "blender": bpy.app.version_string}
try:
    bpy.ops.import_scene.gltf(filepath=path)
    meshes = [o for o in bpy.data.objects if o.type == "MESH"]
    out["meshes"] = len(meshes)
    out["faces"] = sum(len(o.data.polygons) for o in meshes)
    out["shape_keys"] = sum(1 for o in meshes if o.data.shape_keys and len(o.data.shape_keys.key_blocks) > 1)
    out["uv_layers"] = max((len(o.data.uv_layers) for o in meshes), default=0)
    out["color_attributes"] = max((len(o.data.color_attributes) for o in meshes), default=0)
    out["materials"] = len({m.name for o in meshes for m in o.data.materials if m})
    out["images"] = len(bpy.data.images)
    out["actions"] = len(bpy.data.actions)
    out["variants"] = len(getattr(bpy.context.scene, "gltf2_KHR_materials_variants_variants", []))
except Exception as error:  # the add-on reports an unreadable file as an exception
    lines = [line for line in str(error).splitlines() if line.strip()]
    out["error"] = lines[-1] if lines else repr(error)
print("RESULT " + json.dumps(out))
