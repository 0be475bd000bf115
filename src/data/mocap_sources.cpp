#include "data/mocap_sources.h"

#include <algorithm>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/file_util.h"
#include "data/clip_labels.h"
#include "stmc/error.h"

namespace stmc::data {
namespace {

namespace fs = std::filesystem;

std::vector<fs::path> bvh_files(const fs::path& root) {
  std::vector<fs::path> v;
  if (!fs::is_directory(root)) return v;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file() && core::file_extension(e.path().string()) == "bvh")
      v.push_back(e.path());
  std::sort(v.begin(), v.end());
  return v;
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
  if (found == 0)
    throw_invalid(
        "--mocap: '" + dir_str +
        "' holds none of bandai-namco/, accad-male1/, reactidle/, cmu-subjects-1-7/, "
        "cmu-131-bvh11/ (extract each tarball into a folder of its name; see docs/data.md)");
  std::sort(scan.clips.begin(), scan.clips.end(),
            [](const ClipSource& a, const ClipSource& b) { return a.id < b.id; });
  return scan;
}

}  // namespace stmc::data
