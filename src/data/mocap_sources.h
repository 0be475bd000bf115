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
#pragma once

#include <string>
#include <vector>

#include "data/captions.h"

namespace stmc::data {

struct ClipSource {
  std::string id;      // unique and stable: "<source>/<file stem>", e.g. "accad/Male1_B3_Walk"
  std::string source;  // "bandai", "accad", "reactidle", "cmu", "cmu131"
  std::string path;    // the BVH file
  std::string table;   // the retarget table (retarget_table())
  ClipLabel label;
};

struct SourceScan {
  std::vector<ClipSource> clips;   // sorted by id
  std::vector<std::string> notes;  // "reactidle: not found in DIR (skipped)", label problems
};

// Throws Error(kInvalidInput) when `dir` is not a folder or holds no known source.
SourceScan scan_mocap_dir(const std::string& dir);

}  // namespace stmc::data
