// The project (docs/web.md "Projects"): filled in by the next step.
export function saveProject() {}
