// The request limits the server reports (GET /api/health "limits", docs/api.md) put on the
// option inputs, so that the page states none of its own: the guidance weight, the denoising
// steps (the model's T), the overlap and the strips' times (seconds).
const kInputLimits = [
  ['opt-guidance', 'max_guidance'],
  ['opt-steps', 'max_steps'],
  ['opt-overlap', 'max_overlap_s'],
  ['strip-start', 'max_duration_s'],
  ['strip-end', 'max_duration_s'],
];

// Sets the `max` of each input that `byId` finds; call it again for inputs built later (the
// strip inspector). Limits the server does not report leave an input unbounded.
export function applyLimits(limits, byId) {
  if (!limits) return;
  for (const [id, key] of kInputLimits) {
    const el = byId(id);
    if (el && typeof limits[key] === 'number') el.max = String(limits[key]);
  }
}
