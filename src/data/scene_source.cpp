#include "data/scene_source.h"

#include <assimp/config.h>
#include <assimp/scene.h>
#include <algorithm>
#include <assimp/Importer.hpp>
#include <cmath>
#include <filesystem>
#include <map>
#include <memory>

#include "stmc/error.h"

namespace stmc::data {
namespace {

struct LoadedScene {
  std::unique_ptr<Assimp::Importer> importer;
  const aiScene* scene = nullptr;
  std::string label;  // the file, for messages
};

LoadedScene read_scene(const std::string* bytes, const std::string& path_or_hint) {
  LoadedScene s;
  s.importer = std::make_unique<Assimp::Importer>();
  // Pivot helper nodes ("$AssimpFbx$_Rotation", ...) folded into their bones.
  s.importer->SetPropertyBool(AI_CONFIG_IMPORT_FBX_PRESERVE_PIVOTS, false);
  if (bytes) {
    s.label = "<memory>." + path_or_hint;
    s.scene = s.importer->ReadFileFromMemory(bytes->data(), bytes->size(), 0, path_or_hint.c_str());
  } else {
    s.label = path_or_hint;
    // From the file itself, so that a .gltf finds its .bin buffers beside it.
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path_or_hint, ec))
      throw_io(path_or_hint + ": no such file");
    s.scene = s.importer->ReadFile(path_or_hint, 0);
  }
  if (!s.scene)
    throw_format(s.label + ": not a scene Assimp can read (" + s.importer->GetErrorString() + ")");
  if (!s.scene->mRootNode) throw_format(s.label + ": the scene has no node tree");
  return s;
}

struct FlatNode {
  const aiNode* node = nullptr;
  int parent = -1;
  std::string name;   // unique among the joints ("#2" for repeats)
  bool joint = true;  // not a mesh node
};

std::vector<FlatNode> flatten(const aiScene* scene) {
  std::vector<FlatNode> out;
  std::map<std::string, int> seen;
  // Depth-first, parents before children.
  std::vector<std::pair<const aiNode*, int>> stack{{scene->mRootNode, -1}};
  while (!stack.empty()) {
    auto [n, parent] = stack.back();
    stack.pop_back();
    FlatNode f;
    f.node = n;
    f.parent = parent;
    f.joint = n->mNumMeshes == 0;
    const std::string base = n->mName.C_Str();
    f.name = base;
    if (f.joint) {
      const int k = ++seen[base];
      if (k > 1) f.name = base + "#" + std::to_string(k);
    } else {
      f.name = base + "#mesh";
    }
    const int self = static_cast<int>(out.size());
    out.push_back(f);
    for (unsigned i = n->mNumChildren; i-- > 0;) stack.push_back({n->mChildren[i], self});
  }
  return out;
}

// The node a channel drives: the first joint of that name, else the first node of that name.
int channel_node(const std::vector<FlatNode>& nodes, const std::string& name) {
  int any = -1;
  for (int i = 0; i < static_cast<int>(nodes.size()); ++i) {
    if (nodes[i].node->mName.C_Str() != name) continue;
    if (nodes[i].joint) return i;
    if (any < 0) any = i;
  }
  return any;
}

double ticks_per_second(const aiAnimation* a) {
  return a->mTicksPerSecond > 0 ? a->mTicksPerSecond : 25.0;  // Assimp's own default
}

// Smallest positive interval between two keys of any channel (ticks), or 0.
double key_step(const aiAnimation* a) {
  double step = 0;
  auto take = [&](double dt) {
    if (dt > 1e-9 && (step == 0 || dt < step)) step = dt;
  };
  for (unsigned c = 0; c < a->mNumChannels; ++c) {
    const aiNodeAnim* ch = a->mChannels[c];
    for (unsigned k = 1; k < ch->mNumPositionKeys; ++k)
      take(ch->mPositionKeys[k].mTime - ch->mPositionKeys[k - 1].mTime);
    for (unsigned k = 1; k < ch->mNumRotationKeys; ++k)
      take(ch->mRotationKeys[k].mTime - ch->mRotationKeys[k - 1].mTime);
  }
  return step;
}

// Equal within what an exporter's re-evaluation of a curve changes (Assimp's stack-end key of
// a Cowboy stack differs from the key before it by up to 0.3 degrees).
bool same(const aiVector3D& a, const aiVector3D& b) {
  return (a - b).Length() <= 1e-3 * std::max(1.0f, a.Length());
}
bool same(const aiQuaternion& a, const aiQuaternion& b) {
  return std::abs(a.w * b.w + a.x * b.x + a.y * b.y + a.z * b.z) >= std::cos(0.5 * M_PI / 180 / 2);
}

// [first, last] key time of one key array, without a padding last key (SceneClip).
template <typename Key>
bool key_range(const Key* keys, unsigned n, double duration, double step, double* first,
               double* last) {
  if (n == 0) return false;
  *first = keys[0].mTime;
  *last = keys[n - 1].mTime;
  if (n >= 2 && std::abs(keys[n - 1].mTime - duration) <= 1e-6 * std::max(1.0, duration) &&
      keys[n - 1].mTime - keys[n - 2].mTime > 1.5 * step &&
      same(keys[n - 1].mValue, keys[n - 2].mValue))
    *last = keys[n - 2].mTime;
  return true;
}

aiQuaternion sample_rotation(const aiQuatKey* keys, unsigned n, double t);

// How many of the last rotation keys of `a` the channel `b` matches (b sampled at their times,
// within 0.5 degrees).
unsigned shared_tail(const aiNodeAnim* a, const aiNodeAnim* b) {
  unsigned n = 0;
  if (b->mNumRotationKeys == 0) return 0;
  const double b_end = b->mRotationKeys[b->mNumRotationKeys - 1].mTime;
  while (n < a->mNumRotationKeys) {
    const aiQuatKey& ka = a->mRotationKeys[a->mNumRotationKeys - 1 - n];
    if (ka.mTime > b_end + 1e-6 || ka.mTime < b->mRotationKeys[0].mTime - 1e-6) break;
    if (!same(ka.mValue, sample_rotation(b->mRotationKeys, b->mNumRotationKeys, ka.mTime))) break;
    ++n;
  }
  return n;
}

std::vector<SceneClip> clip_ranges(const aiScene* scene, const std::string& label) {
  const unsigned n_anim = scene->mNumAnimations;
  // The channel of each node name per animation (for shared tails).
  std::vector<std::map<std::string, const aiNodeAnim*>> by_node(n_anim);
  for (unsigned a = 0; a < n_anim; ++a)
    for (unsigned c = 0; c < scene->mAnimations[a]->mNumChannels; ++c)
      by_node[a][scene->mAnimations[a]->mChannels[c]->mNodeName.C_Str()] =
          scene->mAnimations[a]->mChannels[c];
  std::vector<SceneClip> out;
  for (unsigned a = 0; a < n_anim; ++a) {
    const aiAnimation* an = scene->mAnimations[a];
    SceneClip c;
    c.index = static_cast<int>(a);
    c.name = an->mName.C_Str();
    const double tps = ticks_per_second(an);
    c.file_seconds = an->mDuration / tps;
    const double step = key_step(an);
    double lo = 0, hi = 0;
    bool any = false;
    for (unsigned ci = 0; ci < an->mNumChannels; ++ci) {
      const aiNodeAnim* ch = an->mChannels[ci];
      double f = 0, l = 0;
      double ch_lo = 0, ch_hi = 0;
      bool ch_any = false;
      auto merge = [&](double x0, double x1) {
        ch_lo = ch_any ? std::min(ch_lo, x0) : x0;
        ch_hi = ch_any ? std::max(ch_hi, x1) : x1;
        ch_any = true;
      };
      // Assimp gives a glTF channel that animates only some of translation, rotation and
      // scale one key at time 0 for the others: a single key is a constant, not a time range,
      // unless the channel has nothing else.
      const bool multi =
          ch->mNumPositionKeys > 1 || ch->mNumRotationKeys > 1 || ch->mNumScalingKeys > 1;
      if ((multi ? ch->mNumPositionKeys > 1 : true) &&
          key_range(ch->mPositionKeys, ch->mNumPositionKeys, an->mDuration, step, &f, &l))
        merge(f, l);
      if ((multi ? ch->mNumRotationKeys > 1 : true) &&
          key_range(ch->mRotationKeys, ch->mNumRotationKeys, an->mDuration, step, &f, &l))
        merge(f, l);
      if ((multi ? ch->mNumScalingKeys > 1 : true) &&
          key_range(ch->mScalingKeys, ch->mNumScalingKeys, an->mDuration, step, &f, &l))
        merge(f, l);
      if (!ch_any) continue;
      // A tail of rotation keys that at least half of the other animations (3 or more) share
      // is a layer laid over every stack (the Cowboy's torso), not this clip: the channel's
      // own keys end before it.
      if (n_anim >= 4) {
        std::vector<unsigned> tails;
        for (unsigned b = 0; b < n_anim; ++b) {
          if (b == a) continue;
          const auto it = by_node[b].find(ch->mNodeName.C_Str());
          tails.push_back(it == by_node[b].end() ? 0 : shared_tail(ch, it->second));
        }
        std::sort(tails.rbegin(), tails.rend());
        const unsigned tail = tails[(n_anim - 1) / 2];
        if (tail >= 3)
          ch_hi = tail < ch->mNumRotationKeys
                      ? std::min(ch_hi, ch->mRotationKeys[ch->mNumRotationKeys - 1 - tail].mTime)
                      : ch_lo;
      }
      for (double x : {ch_lo, ch_hi}) {
        if (!std::isfinite(x))
          throw_format(label + ": animation '" + c.name + "', channel '" + ch->mNodeName.C_Str() +
                       "': a key time is not a number");
      }
      lo = any ? std::min(lo, ch_lo) : ch_lo;
      hi = any ? std::max(hi, ch_hi) : ch_hi;
      any = true;
    }
    c.start_s = lo / tps;
    c.end_s = hi / tps;
    out.push_back(c);
  }
  return out;
}

template <typename Key>
size_t segment(const Key* keys, unsigned n, double t) {
  // The last key with time <= t (0 before the first).
  size_t lo = 0, hi = n;
  while (hi - lo > 1) {
    const size_t mid = (lo + hi) / 2;
    if (keys[mid].mTime <= t)
      lo = mid;
    else
      hi = mid;
  }
  return lo;
}

aiVector3D sample_vector(const aiVectorKey* keys, unsigned n, double t) {
  const size_t i = segment(keys, n, t);
  if (i + 1 >= n || t <= keys[i].mTime) return keys[i].mValue;
  const double span = keys[i + 1].mTime - keys[i].mTime;
  const float w = span > 0 ? static_cast<float>((t - keys[i].mTime) / span) : 0.0f;
  return keys[i].mValue + w * (keys[i + 1].mValue - keys[i].mValue);
}

aiQuaternion sample_rotation(const aiQuatKey* keys, unsigned n, double t) {
  const size_t i = segment(keys, n, t);
  if (i + 1 >= n || t <= keys[i].mTime) return keys[i].mValue;
  const double span = keys[i + 1].mTime - keys[i].mTime;
  const float w = span > 0 ? static_cast<float>((t - keys[i].mTime) / span) : 0.0f;
  aiQuaternion q;
  aiQuaternion::Interpolate(q, keys[i].mValue, keys[i + 1].mValue, w);
  return q.Normalize();
}

// World positions of every node (joints only are kept) for local transforms `local`.
void world_positions(const std::vector<FlatNode>& nodes, const std::vector<aiMatrix4x4>& local,
                     std::vector<double>* out) {
  std::vector<aiMatrix4x4> world(nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) {
    world[i] = nodes[i].parent < 0 ? local[i] : world[nodes[i].parent] * local[i];
    if (!nodes[i].joint) continue;
    out->push_back(world[i].a4);
    out->push_back(world[i].b4);
    out->push_back(world[i].c4);
  }
}

SceneInfo inspect(const LoadedScene& s) {
  SceneInfo info;
  for (const auto& n : flatten(s.scene))
    if (n.joint) info.joint_names.push_back(n.name);
  info.clips = clip_ranges(s.scene, s.label);
  return info;
}

SourceMotion sample_clip(const LoadedScene& s, int animation, double fps) {
  if (!(fps > 0)) throw_invalid(s.label + ": the sampling rate must be positive");
  if (animation < 0 || animation >= static_cast<int>(s.scene->mNumAnimations))
    throw_invalid(s.label + ": no animation " + std::to_string(animation) + " (the file has " +
                  std::to_string(s.scene->mNumAnimations) + ")");
  const auto nodes = flatten(s.scene);
  const auto clips = clip_ranges(s.scene, s.label);
  const SceneClip& clip = clips[animation];
  const aiAnimation* an = s.scene->mAnimations[animation];
  const double tps = ticks_per_second(an);

  SourceMotion m;
  for (const auto& n : nodes)
    if (n.joint) m.joint_names.push_back(n.name);
  m.fps = fps;
  m.n_frames = static_cast<int>(std::floor((clip.end_s - clip.start_s) * fps + 1e-6)) + 1;
  std::vector<aiMatrix4x4> rest(nodes.size());
  for (size_t i = 0; i < nodes.size(); ++i) rest[i] = nodes[i].node->mTransformation;
  world_positions(nodes, rest, &m.rest_positions);

  std::vector<const aiNodeAnim*> driven(nodes.size(), nullptr);
  for (unsigned c = 0; c < an->mNumChannels; ++c) {
    const int i = channel_node(nodes, an->mChannels[c]->mNodeName.C_Str());
    if (i >= 0) driven[i] = an->mChannels[c];
  }
  m.positions.reserve(static_cast<size_t>(m.n_frames) * m.joint_names.size() * 3);
  std::vector<aiMatrix4x4> local(nodes.size());
  for (int k = 0; k < m.n_frames; ++k) {
    const double t = (clip.start_s + k / fps) * tps;
    for (size_t i = 0; i < nodes.size(); ++i) {
      const aiNodeAnim* ch = driven[i];
      if (!ch) {
        local[i] = rest[i];
        continue;
      }
      // A channel without keys of a kind keeps the node's own value of it.
      aiVector3D scale, position;
      aiQuaternion rotation;
      rest[i].Decompose(scale, rotation, position);
      if (ch->mNumPositionKeys)
        position = sample_vector(ch->mPositionKeys, ch->mNumPositionKeys, t);
      if (ch->mNumRotationKeys)
        rotation = sample_rotation(ch->mRotationKeys, ch->mNumRotationKeys, t);
      if (ch->mNumScalingKeys) scale = sample_vector(ch->mScalingKeys, ch->mNumScalingKeys, t);
      local[i] = aiMatrix4x4(scale, rotation, position);
    }
    world_positions(nodes, local, &m.positions);
  }
  for (double x : m.positions)
    if (!std::isfinite(x))
      throw_format(s.label + ": animation '" + clip.name + "' gives a joint position that is " +
                   "not a number");
  return m;
}

}  // namespace

SceneInfo inspect_scene(const std::string& path) {
  return inspect(read_scene(nullptr, path));
}

SourceMotion load_scene_clip(const std::string& path, int animation, double fps) {
  return sample_clip(read_scene(nullptr, path), animation, fps);
}

SceneInfo inspect_scene_memory(const std::string& bytes, const std::string& hint) {
  return inspect(read_scene(&bytes, hint));
}

SourceMotion load_scene_clip_memory(const std::string& bytes, const std::string& hint,
                                    int animation, double fps) {
  return sample_clip(read_scene(&bytes, hint), animation, fps);
}

}  // namespace stmc::data
