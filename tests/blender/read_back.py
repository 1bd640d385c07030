# Reads baked files back through Blender's own importers and modifiers and writes what Blender sees as JSON:
# per job the vertex positions of every frame (flattened x y z per vertex, in the file's own coordinates).
#   blender -b --factory-startup --python-exit-code 1 --python read_back.py -- JOBS.json OUT.json
# JOBS.json: {"fps": rate, "jobs": [job, ...]}, a job one of
#   {"kind": "obj" | "ply", "files": [path per frame]}: each file imported on its own, its vertices as read,
#       and the first file's polygons (face_sizes, face_vertices);
#   {"kind": "pc2" | "mdd", "rest": OBJ path, "cache": path, "frame_start": F, "frames": [scene frame, ...]}:
#       the rest OBJ with a Mesh Cache modifier, evaluated at each scene frame;
#   {"kind": "gltf", "file": path}: the glTF imported, its shape keys evaluated at every key of the action.
# OBJ files are imported with Blender's own axes (forward Y, up Z): no conversion. The glTF importer turns
# glTF's Y-up into Blender's Z-up; positions are turned back into glTF's axes here.
import json
import math
import sys

import bpy
import mathutils

try:
    import numpy

    # Blender 3.4's glTF importer still spells numpy's bool `np.bool`, an alias that numpy 1.24 removed.
    if not hasattr(numpy, "bool"):
        numpy.bool = bool
except ImportError:
    pass


def clear_scene():
    for ob in list(bpy.data.objects):
        bpy.data.objects.remove(ob, do_unlink=True)
    for mesh in list(bpy.data.meshes):
        bpy.data.meshes.remove(mesh)
    for action in list(bpy.data.actions):
        bpy.data.actions.remove(action)


def imported(operator):
    before = set(bpy.data.objects)
    operator()
    return [ob for ob in bpy.data.objects if ob not in before and ob.type == 'MESH']


def matrix_rows(ob):
    return [list(row) for row in ob.matrix_world]


def vertex_positions(mesh):
    flat = [0.0] * (3 * len(mesh.vertices))
    mesh.vertices.foreach_get("co", flat)
    return flat


def evaluated_positions(ob):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = ob.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    flat = vertex_positions(mesh)
    evaluated.to_mesh_clear()
    return flat


def import_obj(path):
    return imported(lambda: bpy.ops.wm.obj_import(filepath=path, forward_axis='Y', up_axis='Z'))


def read_meshes(job):
    frames, matrices = [], []
    faces = {}
    for path in job["files"]:
        if job["kind"] == "obj":
            obs = import_obj(path)
        else:
            obs = imported(lambda: bpy.ops.import_mesh.ply(filepath=path))
        if len(obs) != 1:
            raise RuntimeError(f"{path}: {len(obs)} mesh objects imported")
        mesh = obs[0].data
        frames.append(vertex_positions(mesh))
        matrices.append(matrix_rows(obs[0]))
        if not faces:
            sizes = [0] * len(mesh.polygons)
            mesh.polygons.foreach_get("loop_total", sizes)
            corners = [0] * len(mesh.loops)
            mesh.loops.foreach_get("vertex_index", corners)
            faces = {"face_sizes": sizes, "face_vertices": corners}
        clear_scene()
    return {"frames": frames, "matrices": matrices, **faces}


def read_cache(job):
    obs = import_obj(job["rest"])
    if len(obs) != 1:
        raise RuntimeError(f"{job['rest']}: {len(obs)} mesh objects imported")
    ob = obs[0]
    modifier = ob.modifiers.new("take", 'MESH_CACHE')
    modifier.cache_format = 'PC2' if job["kind"] == "pc2" else 'MDD'
    modifier.filepath = job["cache"]
    modifier.frame_start = job["frame_start"]
    settings = {
        "forward_axis": modifier.forward_axis,
        "up_axis": modifier.up_axis,
        "flip_axis": sorted(modifier.flip_axis),
        "deform_mode": modifier.deform_mode,
        "time_mode": modifier.time_mode,
        "play_mode": modifier.play_mode,
        "frame_scale": modifier.frame_scale,
        "factor": modifier.factor,
    }
    scene = bpy.context.scene
    frames = []
    for frame in job["frames"]:
        scene.frame_set(frame)
        frames.append(evaluated_positions(ob))
    result = {"frames": frames, "matrices": [matrix_rows(ob)], "modifier": settings}
    clear_scene()
    return result


def from_blender_axes(flat, matrix):
    # Blender's Z-up (x, y, z) is glTF's Y-up (x, z, -y).
    out = [0.0] * len(flat)
    for i in range(0, len(flat), 3):
        p = matrix @ mathutils.Vector((flat[i], flat[i + 1], flat[i + 2]))
        out[i], out[i + 1], out[i + 2] = p.x, p.z, -p.y
    return out


def read_gltf(job):
    obs = imported(lambda: bpy.ops.import_scene.gltf(filepath=job["file"]))
    if len(obs) != 1:
        raise RuntimeError(f"{job['file']}: {len(obs)} mesh objects imported")
    ob = obs[0]
    # The rest pose is the mesh itself: the node's own motion (the head's) is animated, not part of it.
    rest = from_blender_axes(vertex_positions(ob.data), mathutils.Matrix.Identity(4))
    keys = ob.data.shape_keys
    result = {"rest": rest, "shape_keys": 0, "key_frames": [], "frames": [], "slider_min": [], "slider_max": []}
    if keys is not None:
        blocks = [block for block in keys.key_blocks if block != keys.reference_key]
        result["shape_keys"] = len(blocks)
        result["slider_min"] = [block.slider_min for block in blocks]
        result["slider_max"] = [block.slider_max for block in blocks]
    # The keys of the shape keys' action, or of the object's (the head's motion on the node).
    for owner in (keys, ob):
        action = owner.animation_data.action if owner is not None and owner.animation_data else None
        if action is not None and action.fcurves and not result["key_frames"]:
            result["key_frames"] = [point.co.x for point in action.fcurves[0].keyframe_points]
    scene = bpy.context.scene
    for frame in result["key_frames"]:
        whole = math.floor(frame + 1e-6)
        scene.frame_set(whole, subframe=max(0.0, frame - whole))
        result["frames"].append(from_blender_axes(evaluated_positions(ob), ob.matrix_world.copy()))
    clear_scene()
    return result


def main():
    arguments = sys.argv[sys.argv.index("--") + 1:]
    with open(arguments[0]) as file:
        request = json.load(file)
    scene = bpy.context.scene
    scene.render.fps = round(request["fps"])
    scene.render.fps_base = round(request["fps"]) / request["fps"]
    clear_scene()
    readers = {"obj": read_meshes, "ply": read_meshes, "pc2": read_cache, "mdd": read_cache, "gltf": read_gltf}
    results = []
    for job in request["jobs"]:
        result = readers[job["kind"]](job)
        result["kind"] = job["kind"]
        results.append(result)
    with open(arguments[1], "w") as file:
        json.dump({"blender": bpy.app.version_string, "fps": scene.render.fps / scene.render.fps_base,
                   "jobs": results}, file)


main()
