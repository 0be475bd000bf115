// Finding the clips of the motion-capture sources in a folder (docs/data.md, "Input layout").
//
// The folder holds one sub-folder per source, named after its tarball in ../shared/mocap
// (`tar xJf NAME.tar.xz -C DIR/NAME`, or a `git clone` of the source repository renamed so):
//   bandai-namco/       dataset/Bandai-Namco-Research-Motiondataset-{1,2}/data/*.bvh
//   accad-male1/        bvh/Male1_*.bvh
//   reactidle/          {acted,genuine}/*.bvh
//   cmu-subjects-1-7/   All_BVH/subjects/NNN/NNN_TT.bvh + "CMU data.csv"
//   cmu-131-bvh11/      resources/131_0{1,2,3}.bvh + resources/README.md  (../shared/mocap-extra)
// and optionally kitml-cmu-sentences.json (KIT sentences for CMU trials). Missing sources are
// skipped with a note; a folder with none of them is an error.
//
// The sets of ../shared/mocap-extra (issue 26; docs/data.md, "Extra sources"), each extracted
// into a folder named after its tarball; an absent one is skipped without a note:
//   quaternius-cc0/         **/*.fbx, one clip per animation stack (Assimp), labels from the
//                           stack names; stylized (artist keyframes)
//   kaykit-cc0/             **/*.glb, one clip per glTF animation; stylized
//   deepmimic-mit/          */labels.json + data/motions/humanoid3d_*.txt (DeepMimic JSON)
//   animated-drawings-mit/  */labels.json + examples/bvh/**/*.bvh
//   cmu-135-karate-fbx/     */labels.json + Animation/135_0?.fbx (Assimp)
// Clips whose name or label gives no catalogued action are skipped with a note.
#pragma once

#include <string>
#include <vector>

#include "data/captions.h"
#include "data/retarget.h"

namespace stmc::data {

struct ClipSource {
  std::string id;      // unique and stable: "<source>/<file stem>", e.g. "accad/Male1_B3_Walk"
  std::string source;  // "bandai", "accad", "reactidle", "cmu", "cmu131"
  std::string path;    // the BVH file
  std::string table;   // the retarget table (retarget_table())
  ClipLabel label;
  // How `path` is read: "bvh" (io/bvh_reader.h), "scene" (FBX/glTF through Assimp; `animation`
  // is the clip's index in the file), "deepmimic" (data/deepmimic_source.h).
  std::string format = "bvh";
  int animation = -1;
  // Keyframed by an artist (Quaternius, KayKit), not captured: the builder may weight these
  // below captured clips (DatasetBuildOptions::stylized_weight).
  bool stylized = false;
};

// The clip's source motion: BVH by its own frame rate, scenes and DeepMimic files sampled at
// `fps` (the retargeter's output rate). Throws like the readers (kIo, kFormat naming the file).
SourceMotion load_clip_motion(const ClipSource& clip, double fps);

struct SourceScan {
  std::vector<ClipSource> clips;   // sorted by id
  std::vector<std::string> notes;  // "reactidle: not found in DIR (skipped)", label problems
};

// Throws Error(kInvalidInput) when `dir` is not a folder or holds no known source.
SourceScan scan_mocap_dir(const std::string& dir);

}  // namespace stmc::data
