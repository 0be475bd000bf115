// FBX and glTF animations as retargeting sources, read with Assimp (Debian libassimp-dev).
//
// A scene file holds a node tree (bones, meshes, helpers) and any number of animations (FBX
// animation stacks, glTF animations); each animation is one clip. Per clip, every node's world
// position is sampled at a fixed rate from the animation's channels (keys interpolated: lerp of
// translation and scale, slerp of rotation; nodes without a channel keep their node transform),
// over the clip's real key range (scene_clip_range), and the node transforms without animation
// give the rest pose (SourceMotion::rest_positions). Nodes that carry meshes are not joints;
// names that repeat get "#2", "#3", ... after the first (the bone's) occurrence.
#pragma once

#include <string>
#include <vector>

#include "data/retarget.h"

namespace stmc::data {

struct SceneClip {
  int index = 0;     // the animation's index in the file
  std::string name;  // as the file names it ("Armature|Clip", "Throw")
  // The real key range in seconds: from the first to the last key of the animation's channels,
  // without (a) a last key that Assimp adds at the stack's end when it repeats the key before
  // it more than a frame earlier (FBX stacks whose timeline is longer than their motion: every
  // Cowboy stack reports 6.67 s) and (b) channels of more than two keys whose keys are the same
  // in at least half (and at least 3) of the file's animations (a layer shared by the stacks,
  // not the clip: the Cowboy's Torso curve is in 19 of its 20). end_s == start_s: one pose.
  double start_s = 0;
  double end_s = 0;
  double file_seconds = 0;  // the length the file reports (Assimp's duration)
};

struct SceneInfo {
  std::vector<std::string> joint_names;  // the scene's non-mesh nodes, depth-first
  std::vector<SceneClip> clips;
};

// Throws Error(kFormat) naming the file when Assimp cannot read it or it has no node tree;
// Error(kIo) when it cannot be opened.
SceneInfo inspect_scene(const std::string& path);

// Clip `animation` of the file sampled at `fps` over its key range (scene_clip's start_s to
// end_s; one frame when they are equal). Throws Error(kInvalidInput) naming the file and the
// animation for an index out of range or a non-positive fps.
SourceMotion load_scene_clip(const std::string& path, int animation, double fps);

// The same from memory (tests): `hint` is the format's file extension ("gltf", "glb", "fbx").
SceneInfo inspect_scene_memory(const std::string& bytes, const std::string& hint);
SourceMotion load_scene_clip_memory(const std::string& bytes, const std::string& hint,
                                    int animation, double fps);

}  // namespace stmc::data
