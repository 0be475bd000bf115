// Automatic body parts for `stmc generate` and `stmc serve` (issue 4 item 8, docs/bodyparts.md):
// an interval that names no body parts gets the parts predicted from its text by the shipped
// predictor (models/bodyparts.safetensors); every choice is reported so the user sees it and
// can override it by writing the parts in the timeline. `stmc plan` keeps the reference's
// semantics (no autofill: an interval without parts is rejected).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "stmc/timeline.h"

namespace stmc {

class BodyPartAutofill {
 public:
  // `path` empty: the shipped predictor (default_body_part_model()). Throws Error naming the file.
  static BodyPartAutofill load(const std::string& path = "");
  BodyPartAutofill(BodyPartAutofill&&) noexcept;
  BodyPartAutofill& operator=(BodyPartAutofill&&) noexcept;
  ~BodyPartAutofill();

  // True when some interval of the timeline names no body part.
  static bool needed(const Timeline& timeline);
  // Fills the intervals without parts; one note per filled interval, e.g.
  //   "walk.txt:2: 'wave with the left hand' -> left arm (p=0.97)".
  std::vector<std::string> fill(Timeline& timeline) const;

 private:
  struct Impl;
  explicit BodyPartAutofill(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace stmc
