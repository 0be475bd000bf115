#include "stmc/body_part_autofill.h"

#include "stmc/shipped_models.h"
#include "text/body_part_fill.h"
#include "text/body_part_predictor.h"

namespace stmc {

struct BodyPartAutofill::Impl {
  text::BodyPartPredictor predictor;
};

BodyPartAutofill::BodyPartAutofill(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
BodyPartAutofill::BodyPartAutofill(BodyPartAutofill&&) noexcept = default;
BodyPartAutofill& BodyPartAutofill::operator=(BodyPartAutofill&&) noexcept = default;
BodyPartAutofill::~BodyPartAutofill() = default;

BodyPartAutofill BodyPartAutofill::load(const std::string& path) {
  auto impl = std::make_unique<Impl>();
  impl->predictor = text::BodyPartPredictor::load(path.empty() ? default_body_part_model() : path);
  return BodyPartAutofill(std::move(impl));
}

bool BodyPartAutofill::needed(const Timeline& timeline) {
  for (const auto& iv : timeline.intervals)
    if (iv.bodyparts == 0) return true;
  return false;
}

std::vector<std::string> BodyPartAutofill::fill(Timeline& timeline) const {
  return text::fill_missing_body_parts(timeline, impl_->predictor);
}

}  // namespace stmc
