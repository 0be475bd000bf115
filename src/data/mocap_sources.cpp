#include "data/mocap_sources.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <tuple>

#include "core/file_util.h"
#include "core/json_input.h"
#include "data/bvh_source.h"
#include "data/clip_labels.h"
#include "data/deepmimic_source.h"
#include "data/scene_source.h"
#include "io/bvh_reader.h"
#include "stmc/error.h"

namespace stmc::data {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> files_with_extension(const fs::path& root, const std::string& ext) {
  std::vector<fs::path> v;
  if (!fs::is_directory(root)) return v;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file() && core::file_extension(e.path().string()) == ext)
      v.push_back(e.path());
  std::sort(v.begin(), v.end());
  return v;
}

std::vector<fs::path> bvh_files(const fs::path& root) {
  return files_with_extension(root, "bvh");
}

// The labels.json of an extra set: in its folder or one folder below (the tarballs keep the
// repository's folder); "" when there is none.
fs::path find_labels(const fs::path& root) {
  if (fs::is_regular_file(root / "labels.json")) return root / "labels.json";
  std::vector<fs::path> found;
  for (const auto& e : fs::directory_iterator(root))
    if (e.is_directory() && fs::is_regular_file(e.path() / "labels.json"))
      found.push_back(e.path() / "labels.json");
  std::sort(found.begin(), found.end());
  return found.empty() ? fs::path() : found[0];
}

// labels.json: {"relative/path": {"action": "...", ...}, "_source": {...}} -> path -> action.
std::vector<std::pair<fs::path, std::string>> read_labels(const fs::path& file) {
  nlohmann::json j;
  if (const auto err = core::parse_json_input(core::read_file(file.string()), j))
    throw_format(file.string() + ": " + core::describe(*err));
  if (!j.is_object()) throw_format(file.string() + ": not a JSON object of files");
  std::vector<std::pair<fs::path, std::string>> out;
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it.key() == "_source") continue;
    if (!it.value().is_object() || !it.value().contains("action") ||
        !it.value()["action"].is_string())
      throw_format(file.string() + ": \"" + it.key() + "\" has no \"action\" string");
    out.emplace_back(file.parent_path() / it.key(), it.value()["action"].get<std::string>());
  }
  return out;
}

// The built-in retarget table of a skeleton, or "" (with a note) when none fits.
std::string table_for(const std::vector<std::string>& joints, const std::string& what,
                      std::vector<std::string>* notes) {
  const RetargetTable* t = detect_retarget_table(joints);
  if (!t) notes->push_back(what + ": no retarget table fits its joint names (skipped)");
  return t ? t->name : "";
}

// "1","1","playground - ..." -> fields, with CSV quoting.
std::vector<std::string> csv_fields(const std::string& line) {
  std::vector<std::string> f(1);
  bool quoted = false;
  for (char c : line) {
    if (c == '"')
      quoted = !quoted;
    else if (c == ',' && !quoted)
      f.emplace_back();
    else if (c != '\r')
      f.back() += c;
  }
  return f;
}

// "001_01" -> "01_01" (KIT keys use two-digit subjects).
std::string kit_key(int subject, int trial) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%02d_%02d", subject, trial);
  return buf;
}

}  // namespace

SourceScan scan_mocap_dir(const std::string& dir_str) {
  const fs::path dir(dir_str);
  if (!fs::is_directory(dir)) throw_invalid("--mocap: '" + dir_str + "' is not a folder");
  SourceScan scan;
  int found = 0;
  auto note_missing = [&](const std::string& name) {
    scan.notes.push_back(name + ": not found in " + dir_str + " (skipped)");
  };
  auto add = [&](ClipSource c) { scan.clips.push_back(std::move(c)); };

  // Bandai Namco.
  if (fs::is_directory(dir / "bandai-namco")) {
    ++found;
    for (const auto& p : bvh_files(dir / "bandai-namco")) {
      const std::string stem = p.stem().string();
      try {
        add({"bandai/" + stem, "bandai", p.string(), "bandai", bandai_label(stem)});
      } catch (const Error& e) {
        scan.notes.push_back(std::string(e.what()) + " (skipped)");
      }
    }
  } else {
    note_missing("bandai-namco");
  }
  // ACCAD Male1.
  if (fs::is_directory(dir / "accad-male1")) {
    ++found;
    for (const auto& p : bvh_files(dir / "accad-male1")) {
      const std::string stem = p.stem().string();
      try {
        add({"accad/" + stem, "accad", p.string(), "accad", accad_label(stem)});
      } catch (const Error& e) {
        scan.notes.push_back(std::string(e.what()) + " (skipped)");
      }
    }
  } else {
    note_missing("accad-male1");
  }
  // ReActIdle.
  if (fs::is_directory(dir / "reactidle")) {
    ++found;
    for (const auto& p : bvh_files(dir / "reactidle")) {
      const std::string folder = p.parent_path().filename().string();
      if (folder != "acted" && folder != "genuine") continue;
      add({"reactidle/" + folder + "_" + p.stem().string(), "reactidle", p.string(), "reactidle",
           reactidle_label(folder)});
    }
  } else {
    note_missing("reactidle");
  }
  // KIT sentences, keyed "SS_TT".
  std::map<std::string, std::vector<std::string>> kit;
  for (const fs::path& k : {dir / "kitml-cmu-sentences.json"}) {
    if (!fs::is_regular_file(k)) continue;
    const auto j = nlohmann::json::parse(core::read_file(k.string()));
    for (auto it = j.begin(); it != j.end(); ++it)
      for (const auto& s : it.value()) kit[it.key()].push_back(s.get<std::string>());
  }
  // iClone CMU subjects 1-7.
  if (fs::is_directory(dir / "cmu-subjects-1-7")) {
    ++found;
    std::map<std::string, std::string> desc;  // "001_01" -> description
    const fs::path csv = dir / "cmu-subjects-1-7" / "CMU data.csv";
    if (fs::is_regular_file(csv)) {
      std::istringstream in(core::read_file(csv.string()));
      std::string line;
      std::getline(in, line);  // header
      while (std::getline(in, line)) {
        const auto f = csv_fields(line);
        if (f.size() < 3 || f[0].empty() || f[1].empty()) continue;
        try {
          char key[32];
          std::snprintf(key, sizeof(key), "%03d_%02d", std::stoi(f[0]), std::stoi(f[1]));
          desc[key] = f[2];
        } catch (const std::exception&) {
        }
      }
    } else {
      scan.notes.push_back(
          "cmu-subjects-1-7: no 'CMU data.csv' (CMU clips have no labels, skipped)");
    }
    for (const auto& p : bvh_files(dir / "cmu-subjects-1-7")) {
      const std::string stem = p.stem().string();
      auto d = desc.find(stem);
      if (d == desc.end()) {
        scan.notes.push_back("cmu: " + stem + " has no description (skipped)");
        continue;
      }
      int subject = 0, trial = 0;
      if (std::sscanf(stem.c_str(), "%d_%d", &subject, &trial) != 2) continue;
      auto k = kit.find(kit_key(subject, trial));
      add({"cmu/" + stem, "cmu", p.string(), "iclone",
           cmu_label(d->second, k == kit.end() ? std::vector<std::string>{} : k->second)});
    }
  } else {
    note_missing("cmu-subjects-1-7");
  }
  // CMU 131 (bvh11 resources): descriptions from its README ("131_01\tStart Walk Stop").
  if (fs::is_directory(dir / "cmu-131-bvh11")) {
    ++found;
    std::map<std::string, std::string> desc;
    const fs::path readme = dir / "cmu-131-bvh11" / "resources" / "README.md";
    if (fs::is_regular_file(readme)) {
      std::istringstream in(core::read_file(readme.string()));
      std::string line;
      while (std::getline(in, line)) {
        const size_t tab = line.find('\t');
        if (tab == 6 && line.compare(0, 4, "131_") == 0) desc[line.substr(0, 6)] = line.substr(7);
      }
    }
    for (const auto& p : bvh_files(dir / "cmu-131-bvh11")) {
      const std::string stem = p.stem().string();
      auto d = desc.find(stem);
      if (d == desc.end()) continue;  // the scaled copies and others without a label
      auto k = kit.find(stem);
      ClipLabel l = cmu_label(d->second, k == kit.end() ? std::vector<std::string>{} : k->second);
      l.source = "cmu131";
      add({"cmu131/" + stem, "cmu131", p.string(), "cmu-asf", l});
    }
  } else {
    note_missing("cmu-131-bvh11");
  }
  // The extra sets (mocap_sources.h); absent ones are skipped silently.
  const fs::path quaternius = dir / "quaternius-cc0", kaykit = dir / "kaykit-cc0";
  for (const auto& [root, source, ext] :
       {std::make_tuple(quaternius, std::string("quaternius"), std::string("fbx")),
        std::make_tuple(kaykit, std::string("kaykit"), std::string("glb"))}) {
    if (!fs::is_directory(root)) continue;
    ++found;
    for (const auto& p : files_with_extension(root, ext)) {
      const std::string stem = p.stem().string();
      SceneInfo info;
      try {
        info = inspect_scene(p.string());
      } catch (const Error& e) {
        scan.notes.push_back(source + ": " + e.what() + " (skipped)");
        continue;
      }
      const std::string table = table_for(info.joint_names, source + "/" + stem, &scan.notes);
      if (table.empty()) continue;
      for (const auto& c : info.clips) {
        const std::string clip_name = c.name.substr(c.name.rfind('|') + 1);
        const std::string id = source + "/" + stem + "/" + clip_name;
        if (c.end_s <= c.start_s) {
          scan.notes.push_back(id + ": a single frame (a pose, not a motion; skipped)");
          continue;
        }
        ClipLabel label;
        if (!extra_clip_label(source, c.name, &label)) {
          scan.notes.push_back(id + ": no catalogued action for the clip name (skipped)");
          continue;
        }
        ClipSource cs{id, source, p.string(), table, label};
        cs.format = "scene";
        cs.animation = c.index;
        cs.stylized = true;
        add(std::move(cs));
      }
    }
  }
  // Sets with a labels.json: DeepMimic (its JSON), AnimatedDrawings (BVH), CMU 135 (FBX).
  for (const auto& [folder, source] :
       {std::make_pair(std::string("deepmimic-mit"), std::string("deepmimic")),
        std::make_pair(std::string("animated-drawings-mit"), std::string("animdraw")),
        std::make_pair(std::string("cmu-135-karate-fbx"), std::string("cmu135"))}) {
    const fs::path root = dir / folder;
    if (!fs::is_directory(root)) continue;
    ++found;
    const fs::path labels = find_labels(root);
    if (labels.empty()) {
      scan.notes.push_back(folder + ": no labels.json (skipped)");
      continue;
    }
    std::vector<std::pair<fs::path, std::string>> entries;
    try {
      entries = read_labels(labels);
    } catch (const Error& e) {
      scan.notes.push_back(std::string(e.what()) + " (skipped)");
      continue;
    }
    for (const auto& [path, action] : entries) {
      const std::string id = source + "/" + path.stem().string();
      ClipLabel label;
      if (!extra_clip_label(source, action, &label)) {
        scan.notes.push_back(id + ": no catalogued action for \"" + action + "\" (skipped)");
        continue;
      }
      if (!fs::is_regular_file(path)) {
        scan.notes.push_back(id + ": " + path.string() + " is missing (skipped)");
        continue;
      }
      ClipSource cs{id, source, path.string(), "", label};
      try {
        if (source == "deepmimic") {
          cs.format = "deepmimic";
          cs.table = "deepmimic";
        } else if (source == "animdraw") {
          cs.table = table_for(source_motion_from_bvh(io::load_bvh(path.string())).joint_names, id,
                               &scan.notes);
        } else {
          cs.format = "scene";
          cs.animation = 0;
          cs.table = table_for(inspect_scene(path.string()).joint_names, id, &scan.notes);
        }
      } catch (const Error& e) {
        scan.notes.push_back(id + ": " + e.what() + " (skipped)");
        continue;
      }
      if (!cs.table.empty()) add(std::move(cs));
    }
  }
  if (found == 0)
    throw_invalid(
        "--mocap: '" + dir_str +
        "' holds none of bandai-namco/, accad-male1/, reactidle/, cmu-subjects-1-7/, "
        "cmu-131-bvh11/, quaternius-cc0/, kaykit-cc0/, deepmimic-mit/, animated-drawings-mit/, "
        "cmu-135-karate-fbx/ (extract each tarball into a folder of its name; see docs/data.md)");
  std::sort(scan.clips.begin(), scan.clips.end(),
            [](const ClipSource& a, const ClipSource& b) { return a.id < b.id; });
  return scan;
}

SourceMotion load_clip_motion(const ClipSource& clip, double fps) {
  if (clip.format == "scene") return load_scene_clip(clip.path, clip.animation, fps);
  if (clip.format == "deepmimic") return load_deepmimic_motion(clip.path, fps);
  if (clip.source == "animdraw") {  // its zero poses are the rigs' rest poses
    const io::Bvh bvh = io::load_bvh(clip.path);
    SourceMotion m = source_motion_from_bvh(bvh);
    m.rest_positions = bvh_rest_positions(bvh);
    return m;
  }
  return load_source_motion(clip.path);
}

}  // namespace stmc::data
